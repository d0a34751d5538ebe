#include <interfero/io/nifti.hpp>
#include <interfero/io/volume_io.hpp>

#include "builtin_readers.hpp"

#include <nifti2_io.h>
#include <spdlog/spdlog.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <vector>

#include "byte_stream.hpp"
#include "samples.hpp"

namespace interfero::io {

namespace {

int32_t read_i32(std::span<const std::byte> b, size_t off) {
  int32_t v;
  std::memcpy(&v, b.data() + off, 4);
  return v;
}

// 0: not NIfTI; 1 or 2: the version. `swapped` when the header is in the other byte order.
int nifti_version(std::span<const std::byte> b, bool* swapped) {
  auto is = [&](size_t off, const char* magic, size_t n) { return std::memcmp(b.data() + off, magic, n) == 0; };
  if (b.size() >= 348) {
    const int32_t s = read_i32(b, 0);
    if ((s == 348 || int32_t(__builtin_bswap32(uint32_t(s))) == 348) &&
        (is(344, "n+1\0", 4) || is(344, "ni1\0", 4))) {
      if (swapped) *swapped = s != 348;
      return 1;
    }
  }
  if (b.size() >= 540) {
    const int32_t s = read_i32(b, 0);
    if ((s == 540 || int32_t(__builtin_bswap32(uint32_t(s))) == 540) && (is(4, "n+2\0", 4) || is(4, "ni2\0", 4))) {
      if (swapped) *swapped = s != 540;
      return 2;
    }
  }
  return 0;
}

bool sample_for(int dt, detail::Sample* s) {
  switch (dt) {
    case DT_UINT8: *s = detail::Sample::U8; return true;
    case DT_INT8: *s = detail::Sample::I8; return true;
    case DT_UINT16: *s = detail::Sample::U16; return true;
    case DT_INT16: *s = detail::Sample::I16; return true;
    case DT_UINT32: *s = detail::Sample::U32; return true;
    case DT_INT32: *s = detail::Sample::I32; return true;
    case DT_FLOAT32: *s = detail::Sample::F32; return true;
    case DT_FLOAT64: *s = detail::Sample::F64; return true;
    default: return false;
  }
}

std::string unit_name(int xyz_units) {
  switch (xyz_units) {
    case NIFTI_UNITS_METER: return "m";
    case NIFTI_UNITS_MM: return "mm";
    case NIFTI_UNITS_MICRON: return "um";
    default: return "mm";
  }
}

struct NimDeleter {
  void operator()(nifti_image* p) const { nifti_image_free(p); }
};

}  // namespace

bool looks_like_nifti(std::span<const std::byte> bytes) { return nifti_version(bytes, nullptr) != 0; }

bool nifti_is_pair(std::span<const std::byte> b) {
  return (b.size() >= 348 && std::memcmp(b.data() + 344, "ni1", 3) == 0) ||
         (b.size() >= 540 && std::memcmp(b.data() + 4, "ni2", 3) == 0);
}

namespace {
// A header's meaning, checked: the volume's geometry and type (no voxels) and where its samples are.
struct Layout {
  scene::Volume v;
  NiftiInfo info;
  detail::Sample sample = detail::Sample::U8;
  bool swapped = false;
  detail::Rescale rescale;
  uint64_t offset = 0;  // of the first sample in the data (the .nii, or the pair's .img)
  uint64_t need = 0;    // bytes of the first volume's samples
};

// `data_size`: the data's size in bytes when it is known (not for a gzip stream read as it inflates).
Result<Layout> parse_header(std::span<const std::byte> bytes, const std::string& name, std::optional<uint64_t> data_size,
                            bool warn = true) {
  Layout L;
  bool& swapped = L.swapped;
  const int version = nifti_version(bytes, &swapped);
  if (version == 0) return input_error(fmt::format("{}: not a NIfTI-1 or NIfTI-2 header", name));
  NiftiInfo info;
  info.version = version;
  // The fields checked here, in the header's own types, before niftilib interprets anything.
  int64_t dim[8];
  int datatype, bitpix, intent;
  double pixdim[8], vox_offset;
  nifti_1_header h1{};
  nifti_2_header h2{};
  static_assert(sizeof(nifti_1_header) == 348 && sizeof(nifti_2_header) == 540, "NIfTI header layout");
  if (version == 1) {
    std::memcpy(&h1, bytes.data(), sizeof h1);
    if (swapped) nifti_swap_as_nifti1(&h1);
    for (int i = 0; i < 8; ++i) dim[i] = h1.dim[i], pixdim[i] = h1.pixdim[i];
    datatype = h1.datatype;
    bitpix = h1.bitpix;
    intent = h1.intent_code;
    vox_offset = h1.vox_offset;
    info.pair = std::memcmp(h1.magic, "ni1", 3) == 0;
  } else {
    std::memcpy(&h2, bytes.data(), sizeof h2);
    if (swapped) nifti_swap_as_nifti2(&h2);
    for (int i = 0; i < 8; ++i) dim[i] = h2.dim[i], pixdim[i] = h2.pixdim[i];
    datatype = h2.datatype;
    bitpix = h2.bitpix;
    intent = h2.intent_code;
    vox_offset = double(h2.vox_offset);
    info.pair = std::memcmp(h2.magic, "ni2", 3) == 0;
  }
  info.datatype = datatype;
  // CIFTI (intent codes 3000-3099: connectivity matrices, dense or parcellated time series and
  // scalars over brain structures) uses the NIfTI-2 container for data that is not a spatial
  // volume: a 10x10 dense connectivity matrix was read as a 1x1x1 volume of 100 "volumes".
  if (intent >= 3000 && intent <= 3099)
    return input_error(fmt::format("{}: a CIFTI file (NIfTI intent code {}): a matrix over brain structures, not a "
                                   "spatial volume",
                                   name, intent));
  if (dim[0] < 1 || dim[0] > 7) return input_error(fmt::format("{}: dim[0] = {} is not a dimension count (1-7)", name, dim[0]));
  for (int a = 1; a <= 3; ++a) {
    if (a > dim[0]) dim[a] = 1;
    if (dim[a] < 1 || dim[a] > 1000000)
      return input_error(fmt::format("{}: dim[{}] = {} is not a valid voxel count", name, a, dim[a]));
  }
  for (int a = 4; a <= dim[0]; ++a) {
    if (dim[a] < 1 || dim[a] > 1000000)
      return input_error(fmt::format("{}: dim[{}] = {} is not a valid count", name, a, dim[a]));
    info.volumes *= dim[a];
    if (info.volumes > 1000000) return input_error(fmt::format("{}: more than a million volumes", name));
  }
  detail::Sample sample;
  if (!sample_for(datatype, &sample))
    return input_error(fmt::format("{}: NIfTI datatype {} ({}) is not supported (uint8 int8 uint16 int16 uint32 int32 "
                                   "float32 float64)",
                                   name, datatype, nifti_datatype_string(datatype)));
  if (bitpix != 8 * detail::sample_bytes(sample))
    return input_error(fmt::format("{}: bitpix {} does not match datatype {}", name, bitpix, nifti_datatype_string(datatype)));
  for (int a = 1; a <= 3; ++a)
    if (!std::isfinite(pixdim[a])) return input_error(fmt::format("{}: pixdim[{}] is not a finite number", name, a));
  if (!std::isfinite(vox_offset) || vox_offset < 0 || (!info.pair && vox_offset < double(version == 1 ? 348 : 540)))
    return input_error(fmt::format("{}: vox_offset {} is not an offset past the header", name, vox_offset));
  if (info.pair && data_size && *data_size == 0)
    return input_error(fmt::format("{}: a NIfTI header of a .hdr/.img pair; open the .hdr beside its .img", name));
  // (before the conversion: a huge double does not fit uint64)
  if (vox_offset > (data_size ? double(*data_size) : 1e18))
    return input_error(fmt::format("{}: vox_offset {} lies past the end of the data ({} bytes)", name, vox_offset,
                                   data_size.value_or(0)));
  const uint64_t count = uint64_t(dim[1]) * uint64_t(dim[2]) * uint64_t(dim[3]);
  const uint64_t need = count * uint64_t(detail::sample_bytes(sample));
  const uint64_t offset = uint64_t(vox_offset);
  if (data_size && (offset > *data_size || *data_size - offset < need))
    return input_error(fmt::format("{}: truncated: {} data bytes after offset {} where {}x{}x{} {} needs {}", name,
                                   *data_size > offset ? *data_size - offset : 0, offset, dim[1], dim[2], dim[3],
                                   nifti_datatype_string(datatype), need));

  // The header is consistent: let niftilib interpret it (pixdim signs, units, scaling rules).
  nifti_set_debug_level(0);
  std::unique_ptr<nifti_image, NimDeleter> nim(version == 1 ? nifti_convert_n1hdr2nim(h1, nullptr)
                                                            : nifti_convert_n2hdr2nim(h2, nullptr));
  if (!nim) return input_error(fmt::format("{}: niftilib rejects the header", name));
  detail::Rescale rescale;
  // scl_slope 0 means "no scaling" (NIfTI-1 standard).
  if (std::isfinite(nim->scl_slope) && nim->scl_slope != 0.0 && std::isfinite(nim->scl_inter)) {
    rescale.slope = nim->scl_slope;
    rescale.intercept = nim->scl_inter;
  }
  info.scl_slope = rescale.slope;
  info.scl_inter = rescale.intercept;
  if (info.volumes > 1 && warn)
    spdlog::warn("{}: {} volumes (dim[4..] > 1); reading the first", name, info.volumes);
  scene::Volume v;
  v.dims = {dim[1], dim[2], dim[3]};
  const double d[3] = {std::fabs(double(nim->dx)), std::fabs(double(nim->dy)), std::fabs(double(nim->dz))};
  const bool spaced = d[0] > 0 && d[1] > 0 && d[2] > 0;
  for (int a = 0; a < 3; ++a) v.spacing[a] = spaced ? d[a] : 1.0;
  v.unit = spaced ? unit_name(nim->xyz_units) : "voxel";
  if (spaced && warn && nim->xyz_units == NIFTI_UNITS_UNKNOWN) spdlog::warn("{}: xyz_units unknown; spacing taken as mm", name);
  v.type = detail::voxel_type_for(sample, rescale);
  L.v = std::move(v);
  L.info = info;
  L.sample = sample;
  L.rescale = rescale;
  L.offset = offset;
  L.need = need;
  return L;
}
}  // namespace

uint64_t nifti_data_end(std::span<const std::byte> header) {
  auto L = parse_header(header, "", std::nullopt, false);
  return L ? L->offset + L->need : 0;
}

Result<scene::Volume> read_nifti(std::span<const std::byte> bytes, const std::string& name,
                                 std::span<const std::byte> image, NiftiInfo* info_out) {
  const bool pair = nifti_is_pair(bytes);
  IFO_TRY(L, parse_header(bytes, name, pair ? image.size() : bytes.size()));
  const std::span<const std::byte> data = L.info.pair ? image : bytes;
  scene::Volume v = std::move(L.v);
  const uint64_t count = v.voxel_count();
  v.data.resize(count * scene::voxel_type_size(v.type));
  detail::decode_samples(v, 0, data.data() + L.offset, count, L.sample, L.swapped, L.rescale);
  if (info_out) *info_out = L.info;
  return v;
}

Result<scene::Volume> read_nifti(std::span<const std::byte> header, const std::string& name,
                                 const std::shared_ptr<const MappedFile>& data, bool gzip, const DecodeCache& cache,
                                 NiftiInfo* info_out) {
  IFO_TRY(L, parse_header(header, name, gzip ? std::nullopt : std::optional<uint64_t>(data->bytes().size())));
  if (info_out) *info_out = L.info;
  scene::Volume v = std::move(L.v);
  if (!gzip && detail::usable_in_place(L.sample, L.swapped, L.rescale, L.offset)) {
    // The samples lie as the engine keeps them.
    v.mapped = data;
    v.mapped_offset = size_t(L.offset);
    return v;
  }
  std::shared_ptr<detail::ByteStream> stream;
  if (gzip) {
    IFO_TRY(z, detail::inflate_stream(data, 0, name));
    stream = std::move(z);
    IFO_TRY_STATUS(stream->skip(L.offset));
  } else {
    stream = detail::mapped_stream(data, L.offset, name);
  }
  const uint64_t slice = uint64_t(v.dims[0]) * uint64_t(v.dims[1]);
  auto stored = std::make_shared<std::vector<std::byte>>(slice * uint64_t(detail::sample_bytes(L.sample)));
  const SliceDecoder decode = [=, type = v.type](int64_t, std::byte* out) -> Status {
    IFO_TRY_STATUS(stream->read(stored->data(), stored->size()));
    detail::decode_samples_to(out, type, stored->data(), slice, L.sample, L.swapped, L.rescale);
    return Ok{};
  };
  return cache(std::move(v), decode, name);
}

namespace {

// A .hdr/.img pair: the data sits beside the header (possibly gzip-compressed), used in place or
// decoded through the cache (which it keys) when large.
Result<scene::Volume> read_nifti_pair(Source& s, NiftiInfo& ni) {
  namespace fs = std::filesystem;
  std::error_code ec;
  IFO_TRY(header, s.content());
  fs::path img = s.path();
  if (img.extension() == ".gz") img.replace_extension();
  img.replace_extension(".img");
  if (!fs::exists(img, ec) && fs::exists(img.string() + ".gz", ec)) img += ".gz";
  if (!fs::exists(img, ec))
    return input_error(fmt::format("{}: a NIfTI .hdr whose data file {} does not exist", s.name(), img.string()));
  const uint64_t map_above = s.options().map_above;
  if (const uint64_t img_size = fs::file_size(img, ec); !ec && map_above > 0 && img_size > map_above) {
    IFO_TRY(img_map, MappedFile::open(img));
    const bool gz = is_gzip(img_map->bytes());
    const DecodeCache& cache = s.cache();
    const DecodeCache img_cache = [&](scene::Volume g, const SliceDecoder& d, const fs::path&) {
      return cache(std::move(g), d, img);
    };
    IFO_TRY(v, read_nifti(header, s.name(), img_map, gz, img_cache, &ni));
    s.info().data_files.push_back(img);
    s.note_mapped(img, img_size, v.mapped == img_map);
    return v;
  }
  IFO_TRY(raw, s.read_file(img));
  if (is_gzip(raw)) {
    IFO_TRY(plain, gunzip_bounded(raw, uint64_t(raw.size()) * 1100 + (1u << 20), img.string()));
    raw = std::move(plain);
  }
  return read_nifti(header, s.name(), raw, &ni);
}

}  // namespace

Reader nifti_reader() {
  return {"NIfTI", "NIfTI-1/2", 0, [](const Source& s) { return looks_like_nifti(s.head()) ? Match::strong : Match::none; },
          [](Source& s) -> Result<scene::Volume> {
            const auto head = s.head();
            const auto header = head.first(std::min<size_t>(head.size(), 540));
            const bool pair = nifti_is_pair(head);
            const uint64_t map_above = s.options().map_above;
            NiftiInfo ni;
            Result<scene::Volume> v = input_error("(not read)");
            if (pair) {
              v = read_nifti_pair(s, ni);
            } else if (s.large() && !s.gzip()) {
              // Mapped: adopted where its voxels lie as the engine keeps them, else decoded from it.
              IFO_TRY(mapping, s.mapping());
              v = read_nifti(header, s.name(), mapping, false, s.cache(), &ni);
              if (v) s.note_mapped(s.path(), s.size(), v.value().mapped == mapping);
            } else if (s.gzip() && map_above > 0 && nifti_data_end(head) > map_above) {
              // Voxels that would take more than map_above: inflated as they are decoded, a slice at
              // a time, into the cache (the header, at the stream's start, says how large).
              IFO_TRY(mapping, s.mapping());
              v = read_nifti(header, s.name(), mapping, true, s.cache(), &ni);
              if (s.progress()) s.progress()->total += s.size(), s.progress()->done += s.size();
            } else {
              IFO_TRY(bytes, s.content());
              v = read_nifti(bytes, s.name(), {}, &ni);
            }
            if (v) s.info().nifti = ni;
            return v;
          }};
}

}  // namespace interfero::io
