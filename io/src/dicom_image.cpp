#include "dicom_image.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <type_traits>

#include <spdlog/fmt/fmt.h>

namespace interfero::io::dicom {

namespace {

// An attribute looked for in the image's own data set first, then in the frame's per-frame
// functional group item, then in the shared one (enhanced objects, PS3.3 C.7.6.16): `group` is the
// functional group's macro sequence, e.g. Pixel Measures (0028,9110).
struct Groups {
  std::optional<Attributes> shared;
  std::vector<Attributes> per_frame;
  std::optional<Attributes> macro(uint32_t group, size_t frame) const {
    if (frame < per_frame.size())
      if (auto m = per_frame[frame].first_item(group)) return m;
    if (shared)
      if (auto m = shared->first_item(group)) return m;
    return std::nullopt;
  }
};

Result<std::optional<std::vector<double>>> numbers_in(const Attributes& top, const Groups& g, uint32_t group, uint32_t t,
                                                      size_t frame, const char* what) {
  IFO_TRY(own, top.numbers(t, what));
  if (own) return own;
  if (auto m = g.macro(group, frame)) return m->numbers(t, what);
  return std::optional<std::vector<double>>{};
}

Result<detail::Rescale> rescale_of(const Attributes& a, const std::string& name) {
  const uint32_t slope_tag = tag(0x0028, 0x1053), intercept_tag = tag(0x0028, 0x1052);
  if (a.has(slope_tag) != a.has(intercept_tag))
    return input_error(fmt::format("{}: RescaleIntercept and RescaleSlope must come together", name));
  IFO_TRY(slope, a.numbers(slope_tag, "RescaleSlope"));
  IFO_TRY(intercept, a.numbers(intercept_tag, "RescaleIntercept"));
  detail::Rescale r;
  if (slope && intercept) {
    if (slope->size() != 1 || intercept->size() != 1 || (*slope)[0] == 0.0)
      return input_error(fmt::format("{}: RescaleSlope '{}' / RescaleIntercept '{}' are not usable", name,
                                     a.text(slope_tag).value_or(""), a.text(intercept_tag).value_or("")));
    r = {(*slope)[0], (*intercept)[0]};
  }
  return r;
}

}  // namespace

detail::Sample ImageHeader::sample() const {
  using S = detail::Sample;
  if (float_data) return bits_allocated == 64 ? S::F64 : S::F32;
  switch (bits_allocated) {
    case 1: return S::U8;  // unpacked into 0/1 bytes
    case 8: return is_signed ? S::I8 : S::U8;
    case 32: return is_signed ? S::I32 : S::U32;
    default: return is_signed ? S::I16 : S::U16;
  }
}

uint64_t native_bytes(const ImageHeader& h) {
  const uint64_t pixels = h.pixel_count();
  if (h.bits_allocated == 1) return (pixels + 7) / 8;  // eight to a byte (segmentations)
  const uint64_t bytes = uint64_t(h.bits_allocated / 8);
  if (h.samples == 3 && h.photometric == "YBR_FULL_422") return pixels * bytes * 2;  // chroma shared by pairs
  return pixels * bytes * uint64_t(h.samples);
}

Result<ImageHeader> read_header(const DataSet& ds, std::span<const std::byte> file, const std::string& name) {
  const Attributes a(file, ds.elements, ds.big_endian, name);
  ImageHeader h;
  IFO_TRY(spp, a.us(tag(0x0028, 0x0002), "SamplesPerPixel"));
  IFO_TRY(rows, a.us(tag(0x0028, 0x0010), "Rows"));
  IFO_TRY(cols, a.us(tag(0x0028, 0x0011), "Columns"));
  IFO_TRY(alloc, a.us(tag(0x0028, 0x0100), "BitsAllocated"));
  IFO_TRY(stored, a.us(tag(0x0028, 0x0101), "BitsStored"));
  IFO_TRY(high, a.us(tag(0x0028, 0x0102), "HighBit"));
  IFO_TRY(repr, a.us(tag(0x0028, 0x0103), "PixelRepresentation"));
  IFO_TRY(planar, a.us(tag(0x0028, 0x0006), "PlanarConfiguration"));
  h.samples = spp.value_or(1);
  if (h.samples != 1 && h.samples != 3)
    return input_error(fmt::format("{}: {} samples per pixel; Interfero reads grey-level and colour (3) images", name, h.samples));
  h.photometric = a.text(tag(0x0028, 0x0004)).value_or(h.samples == 3 ? "RGB" : "MONOCHROME2");
  const std::string& pi = h.photometric;
  if (h.samples == 1 && pi != "MONOCHROME1" && pi != "MONOCHROME2")
    return input_error(fmt::format("{}: PhotometricInterpretation '{}'; Interfero reads grey-level (MONOCHROME) and "
                                   "colour (RGB, YBR_FULL, YBR_FULL_422) images",
                                   name, pi));
  if (h.samples == 3 && pi != "RGB" && pi != "YBR_FULL" && pi != "YBR_FULL_422")
    return input_error(fmt::format("{}: a colour image in '{}'; Interfero reads RGB, YBR_FULL and YBR_FULL_422", name, pi));
  if (!rows || !cols || *rows == 0 || *cols == 0)
    return input_error(fmt::format("{}: no image (Rows {} Columns {})", name, rows ? int(*rows) : -1, cols ? int(*cols) : -1));
  h.rows = *rows;
  h.cols = *cols;
  // Float and Double Float Pixel Data (parametric maps) say their sample type by their tag.
  for (const auto& [t, bits] : {std::pair{tag(0x7fe0, 0x0010), 0}, std::pair{tag(0x7fe0, 0x0008), 32},
                                std::pair{tag(0x7fe0, 0x0009), 64}})
    if (const Element* e = a.find(t); e && !h.pixels) {
      h.pixels = e;
      h.float_data = bits != 0;
      if (bits != 0) alloc = uint16_t(bits);
    }
  if (!h.pixels) return input_error(fmt::format("{}: no pixel data", name));
  h.bits_allocated = alloc.value_or(16);
  const int na = h.bits_allocated;
  if (na != 1 && na != 8 && na != 16 && na != 32 && !(h.float_data && na == 64))
    return input_error(fmt::format("{}: BitsAllocated {} is not supported (1, 8, 16, 32; 64 for double float data)", name, na));
  h.bits_stored = stored.value_or(uint16_t(na));
  if (h.bits_stored < 1 || h.bits_stored > na)
    return input_error(fmt::format("{}: BitsStored {} does not fit BitsAllocated {}", name, h.bits_stored, na));
  h.high_bit = high.value_or(uint16_t(h.bits_stored - 1));
  if (h.high_bit >= na || h.high_bit + 1 < h.bits_stored)
    return input_error(fmt::format("{}: HighBit {} does not fit BitsAllocated {} / BitsStored {}", name, h.high_bit, na,
                                   h.bits_stored));
  if (repr && *repr != 0 && *repr != 1)
    return input_error(fmt::format("{}: PixelRepresentation {} is neither 0 nor 1", name, *repr));
  h.is_signed = repr.value_or(0) == 1 && !h.float_data && na != 1;
  if (planar && *planar != 0 && *planar != 1)
    return input_error(fmt::format("{}: PlanarConfiguration {} is neither 0 nor 1", name, *planar));
  h.planar = planar.value_or(0) == 1 && h.samples == 3;
  if (h.samples == 3 && na != 8 && na != 16)
    return input_error(fmt::format("{}: a colour image of {}-bit samples; Interfero reads 8- and 16-bit colour", name, na));
  IFO_TRY(frames, a.numbers(tag(0x0028, 0x0008), "NumberOfFrames"));
  if (frames) {
    const double n = frames->front();
    if (frames->size() != 1 || n < 1 || n > 100000 || n != std::floor(n))
      return input_error(fmt::format("{}: NumberOfFrames '{}' is not a frame count", name,
                                     a.text(tag(0x0028, 0x0008)).value_or("")));
    h.frames = unsigned(n);
  }
  if (h.pixels->encapsulated != ds.encapsulated_syntax)
    return input_error(fmt::format("{}: {} pixel data in a {} transfer syntax", name,
                                   h.pixels->encapsulated ? "encapsulated (compressed)" : "native",
                                   ds.encapsulated_syntax ? "compressed" : "native"));
  if (!h.pixels->encapsulated && h.pixels->length < native_bytes(h))
    return input_error(fmt::format("{}: the pixel data holds {} bytes where {}x{}x{} {}-bit pixels need {}", name,
                                   h.pixels->length, h.cols, h.rows, h.frames, na, native_bytes(h)));

  // Where it lies: the image's own attributes, else the functional groups of an enhanced object.
  Groups g{a.first_item(tag(0x5200, 0x9229)), a.items(tag(0x5200, 0x9230))};
  const uint32_t measures = tag(0x0028, 0x9110), position = tag(0x0020, 0x9113), orientation = tag(0x0020, 0x9116);
  // (projection images give their detector's spacing, scanned film its scanner's)
  IFO_TRY(pixel_spacing, numbers_in(a, g, measures, tag(0x0028, 0x0030), 0, "PixelSpacing"));
  IFO_TRY(imager_spacing, a.numbers(tag(0x0018, 0x1164), "ImagerPixelSpacing"));
  IFO_TRY(scanned_spacing, a.numbers(tag(0x0018, 0x2010), "NominalScannedPixelSpacing"));
  const auto& ps = pixel_spacing ? pixel_spacing : imager_spacing ? imager_spacing : scanned_spacing;
  if (ps) {
    if (ps->size() != 2 || !((*ps)[0] > 0) || !((*ps)[1] > 0))
      return input_error(fmt::format("{}: pixel spacing is not a positive length", name));
    h.spacing[0] = (*ps)[1];  // (the value is "row spacing \ column spacing")
    h.spacing[1] = (*ps)[0];
  }
  // One slice's thickness: the distance to its neighbours, else its own thickness.
  IFO_TRY(between, a.numbers(tag(0x0018, 0x0088), "SpacingBetweenSlices"));
  IFO_TRY(thick, numbers_in(a, g, measures, tag(0x0018, 0x0050), 0, "SliceThickness"));
  for (const auto* z : {&between, &thick})
    if (*z && (*z)->size() == 1 && (**z)[0] > 0) {
      h.spacing[2] = (**z)[0];
      break;
    }
  IFO_TRY(ipp, numbers_in(a, g, position, tag(0x0020, 0x0032), 0, "ImagePositionPatient"));
  if (ipp) {
    if (ipp->size() != 3) return input_error(fmt::format("{}: ImagePositionPatient is not three numbers", name));
    std::copy(ipp->begin(), ipp->end(), h.origin);
  }
  IFO_TRY(iop, numbers_in(a, g, orientation, tag(0x0020, 0x0037), 0, "ImageOrientationPatient"));
  if (iop) {
    if (iop->size() != 6) return input_error(fmt::format("{}: ImageOrientationPatient is not six numbers", name));
    // Unit vectors, as writers round them; refused when they are no directions or not across.
    double* c = h.cosines;
    std::copy(iop->begin(), iop->end(), c);
    for (int k : {0, 3}) {
      const double len = std::sqrt(c[k] * c[k] + c[k + 1] * c[k + 1] + c[k + 2] * c[k + 2]);
      if (!(len > 1e-6)) return input_error(fmt::format("{}: ImageOrientationPatient is not usable", name));
      for (int i = 0; i < 3; ++i) c[k + i] /= len;
    }
    const double n[3] = {c[1] * c[5] - c[2] * c[4], c[2] * c[3] - c[0] * c[5], c[0] * c[4] - c[1] * c[3]};
    if (!(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) > 1e-3))
      return input_error(fmt::format("{}: ImageOrientationPatient's row and column directions are parallel", name));
  }

  // Rescale: the image's Modality LUT, else each frame's Pixel Value Transformation, else an RT
  // dose's DoseGridScaling (Gy a stored unit, PS3.3 C.8.8.3).
  IFO_TRY(own, rescale_of(a, name));
  h.rescale = {own};
  if (own.identity() && !a.has(tag(0x0028, 0x1053))) {
    std::vector<detail::Rescale> per;
    for (size_t k = 0; k < h.frames; ++k) {
      const auto m = g.macro(tag(0x0028, 0x9145), k);
      if (!m) break;
      IFO_TRY(r, rescale_of(*m, name));
      per.push_back(r);
    }
    if (per.size() == h.frames) h.rescale = per;
    IFO_TRY(dose, a.numbers(tag(0x3004, 0x000e), "DoseGridScaling"));
    if (dose && per.empty()) {
      if (dose->size() != 1 || !((*dose)[0] > 0))
        return input_error(fmt::format("{}: DoseGridScaling '{}' is not a positive number", name,
                                       a.text(tag(0x3004, 0x000e)).value_or("")));
      h.rescale = {detail::Rescale{(*dose)[0], 0.0}};
    }
  }

  // A multi-frame image's frames: each at its own Plane Position (enhanced objects), or at the
  // offsets of an RT dose's GridFrameOffsetVector along the normal (relative to the image position
  // when its first is 0, else absolute; PS3.3 C.8.8.3.2: both are offsets from the first here).
  if (h.frames > 1) {
    for (size_t k = 0; k < h.frames && g.per_frame.size() == h.frames; ++k) {
      const auto m = g.per_frame[k].first_item(position);
      if (!m) break;
      IFO_TRY(p, m->numbers(tag(0x0020, 0x0032), "ImagePositionPatient"));
      if (!p || p->size() != 3) break;
      h.frame_positions.push_back({(*p)[0], (*p)[1], (*p)[2]});
    }
    if (h.frame_positions.size() != h.frames) h.frame_positions.clear();
    IFO_TRY(offsets, a.numbers(tag(0x3004, 0x000c), "GridFrameOffsetVector"));
    if (h.frame_positions.empty() && offsets) {
      if (offsets->size() != h.frames)
        return input_error(fmt::format("{}: GridFrameOffsetVector has {} offsets for {} frames", name, offsets->size(), h.frames));
      const double* c = h.cosines;
      const double n[3] = {c[1] * c[5] - c[2] * c[4], c[2] * c[3] - c[0] * c[5], c[0] * c[4] - c[1] * c[3]};
      for (double o : *offsets) {
        const double d = o - offsets->front();
        h.frame_positions.push_back({h.origin[0] + d * n[0], h.origin[1] + d * n[1], h.origin[2] + d * n[2]});
      }
      h.dose_offsets = true;
    }
  } else if (!h.frame_positions.empty()) {
    h.frame_positions.clear();
  }
  return h;
}

namespace {

// Integer samples keep the bits BitsStored says are theirs, at HighBit (PS3.5 8.1.1): the others
// may hold overlays or noise. Signed samples are sign-extended from their top bit.
template <class T>
void keep_stored_bits(std::vector<std::byte>& px, int stored, int shift, bool is_signed) {
  using U = std::make_unsigned_t<T>;
  const U mask = U((uint64_t(1) << stored) - 1);
  const U sign = U(uint64_t(1) << (stored - 1));
  for (size_t i = 0; i + sizeof(T) <= px.size(); i += sizeof(T)) {
    U v;
    std::memcpy(&v, px.data() + i, sizeof v);
    v = U(v >> shift) & mask;
    if (is_signed && (v & sign)) v = U(v | U(~mask));
    std::memcpy(px.data() + i, &v, sizeof v);
  }
}

// A colour image as one sample a pixel: RGB (YBR_FULL converted first, PS3.3 C.7.6.3.1.2),
// interleaved or planar, reduced to its luminance (Rec. 709 weights, as float), or to the channel
// asked for (0 R, 1 G, 2 B, in the stored type).
Status colour_to_one(bool planar, const std::string& pi, uint64_t pixels, int channel, Slice& s) {
  if (channel > 2) return input_error(fmt::format("{}: --channel {} asked for, a colour image has 3 (R, G, B)", s.name, channel));
  const bool ybr = pi.rfind("YBR_FULL", 0) == 0;
  const bool wide = s.sample == detail::Sample::U16 || s.sample == detail::Sample::I16;
  const double full = wide ? 65535.0 : 255.0, half = wide ? 32768.0 : 128.0;
  auto at = [&](uint64_t i, int c) -> double {
    const uint64_t k = planar ? uint64_t(c) * pixels + i : i * 3 + uint64_t(c);
    if (wide) {
      uint16_t v;
      std::memcpy(&v, s.pixels.data() + k * 2, 2);
      return v;
    }
    return std::to_integer<uint8_t>(s.pixels[size_t(k)]);
  };
  std::vector<std::byte> out(static_cast<size_t>(pixels * (channel < 0 ? 4 : (wide ? 2 : 1))));
  for (uint64_t i = 0; i < pixels; ++i) {
    double rgb[3] = {at(i, 0), at(i, 1), at(i, 2)};
    if (ybr) {
      const double y = rgb[0], cb = rgb[1] - half, cr = rgb[2] - half;
      rgb[0] = std::clamp(y + 1.402 * cr, 0.0, full);
      rgb[1] = std::clamp(y - 0.344136 * cb - 0.714136 * cr, 0.0, full);
      rgb[2] = std::clamp(y + 1.772 * cb, 0.0, full);
    }
    if (channel < 0) {
      const float l = float(0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]);
      std::memcpy(out.data() + i * 4, &l, 4);
    } else if (wide) {
      const uint16_t v = uint16_t(std::lround(rgb[channel]));
      std::memcpy(out.data() + i * 2, &v, 2);
    } else {
      out[size_t(i)] = std::byte(uint8_t(std::lround(rgb[channel])));
    }
  }
  s.pixels = std::move(out);
  s.sample = channel < 0 ? detail::Sample::F32 : wide ? detail::Sample::U16 : detail::Sample::U8;
  s.colour = channel < 0 ? 1 : 2;
  return Ok{};
}

// Frames ordered along the slice normal `n` by their positions, the z spacing from their median
// gap and the origin from the first.
Status order_frames(const ImageHeader& h, const double n[3], std::vector<detail::Rescale>& rescale, Slice& s) {
  struct Frame {
    double position;
    std::array<double, 3> ipp;
    unsigned index;
  };
  std::vector<Frame> order;
  for (unsigned k = 0; k < h.frames; ++k) {
    const auto& p = h.frame_positions[k];
    order.push_back({n[0] * p[0] + n[1] * p[1] + n[2] * p[2], p, k});
  }
  std::stable_sort(order.begin(), order.end(), [](const Frame& a, const Frame& b) { return a.position < b.position; });
  std::vector<double> gaps;
  for (size_t k = 1; k < order.size(); ++k) {
    gaps.push_back(order[k].position - order[k - 1].position);
    if (!(gaps.back() > 1e-6))
      return input_error(fmt::format("{}: frames {} and {} lie at the same position ({} mm along the normal)", s.name,
                                     order[k - 1].index + 1, order[k].index + 1, order[k].position));
  }
  std::vector<double> sorted = gaps;
  std::nth_element(sorted.begin(), sorted.begin() + long(sorted.size() / 2), sorted.end());
  const double dz = sorted[sorted.size() / 2];
  const auto [lo, hi] = std::minmax_element(gaps.begin(), gaps.end());
  const size_t frame_bytes = s.pixels.size() / h.frames;
  std::vector<std::byte> reordered(s.pixels.size());
  std::vector<detail::Rescale> reordered_rescale = rescale;
  for (size_t k = 0; k < order.size(); ++k) {
    std::memcpy(reordered.data() + k * frame_bytes, s.pixels.data() + size_t(order[k].index) * frame_bytes, frame_bytes);
    if (rescale.size() == h.frames) reordered_rescale[k] = rescale[order[k].index];
  }
  s.pixels = std::move(reordered);
  rescale = std::move(reordered_rescale);
  s.spacing[2] = dz;
  for (int a = 0; a < 3; ++a) s.origin[a] = order.front().ipp[size_t(a)];
  s.position = order.front().position;
  s.frames_sorted = *hi - *lo > 0.01 * dz ? 2 : 1;
  return Ok{};
}

}  // namespace

Result<Slice> make_slice(const ImageHeader& h, std::span<const std::byte> data, bool big, const std::string& photometric,
                         bool planar, bool from_codec, int channel, const std::string& name) {
  Slice s;
  s.name = name;
  s.dims[0] = h.cols;
  s.dims[1] = h.rows;
  s.dims[2] = h.frames;
  s.sample = h.sample();
  const uint64_t pixels = h.pixel_count();
  const size_t bytes = size_t(detail::sample_bytes(s.sample));
  if (h.bits_allocated == 1) {
    // A segmentation: eight pixels a byte, the first in the least significant bit (PS3.5 8.1.1),
    // the frames one after another without padding; read as 0/1 bytes.
    if (data.size() < (pixels + 7) / 8)
      return input_error(fmt::format("{}: the header claims {}x{}x{} one-bit pixels, more than the data holds", name,
                                     h.cols, h.rows, h.frames));
    s.pixels.resize(static_cast<size_t>(pixels));
    for (uint64_t i = 0; i < pixels; ++i)
      s.pixels[size_t(i)] = std::byte((std::to_integer<uint8_t>(data[size_t(i / 8)]) >> (i % 8)) & 1u);
  } else {
    // (a codec may have expanded the shared chroma already)
    const bool subsampled = h.samples == 3 && photometric == "YBR_FULL_422" &&
                            (!from_codec || data.size() == pixels * bytes * 2);
    const uint64_t need = pixels * bytes * (subsampled ? 2 : uint64_t(h.samples));
    if (data.size() < need || (from_codec && data.size() != need))
      return input_error(fmt::format("{}: {} bytes of pixels where {}x{}x{} pixels of {} samples need {}", name, data.size(),
                                     h.cols, h.rows, h.frames, h.samples, need));
    s.pixels.assign(data.begin(), data.begin() + long(need));
    // Big-endian data sets store each sample's bytes the other way round (OW words, OF floats).
    if (big && bytes > 1)
      for (size_t i = 0; i + bytes <= s.pixels.size(); i += bytes) std::reverse(s.pixels.data() + i, s.pixels.data() + i + bytes);
    if (!h.float_data && h.bits_stored < h.bits_allocated) {
      // (a codec hands over the samples themselves: only a native layout places them at HighBit)
      const int shift = from_codec ? 0 : h.high_bit + 1 - h.bits_stored;
      switch (bytes) {
        case 1: keep_stored_bits<int8_t>(s.pixels, h.bits_stored, shift, h.is_signed); break;
        case 2: keep_stored_bits<int16_t>(s.pixels, h.bits_stored, shift, h.is_signed); break;
        default: keep_stored_bits<int32_t>(s.pixels, h.bits_stored, shift, h.is_signed); break;
      }
    }
    if (subsampled) {
      // Pairs of pixels share their chroma, Y1 Y2 Cb Cr (PS3.3 C.7.6.3.1.2): expanded to three
      // samples a pixel. (8-bit only: the standard allows nothing else here.)
      if (bytes != 1 || h.cols % 2 != 0)
        return input_error(fmt::format("{}: YBR_FULL_422 needs 8-bit samples and an even width", name));
      std::vector<std::byte> full(static_cast<size_t>(pixels * 3));
      for (uint64_t i = 0; i < pixels; i += 2)
        for (uint64_t k = 0; k < 2; ++k) {
          full[size_t(3 * (i + k))] = s.pixels[size_t(2 * i + k)];
          full[size_t(3 * (i + k) + 1)] = s.pixels[size_t(2 * i + 2)];
          full[size_t(3 * (i + k) + 2)] = s.pixels[size_t(2 * i + 3)];
        }
      s.pixels = std::move(full);
    }
    if (h.samples == 3) IFO_TRY_STATUS(colour_to_one(planar && !subsampled, photometric, pixels, channel, s));
  }
  std::copy(h.spacing, h.spacing + 3, s.spacing);
  std::copy(h.origin, h.origin + 3, s.origin);
  std::copy(h.cosines, h.cosines + 6, s.cosines);
  const double* r = s.cosines;
  const double n[3] = {r[1] * r[5] - r[2] * r[4], r[2] * r[3] - r[0] * r[5], r[0] * r[4] - r[1] * r[3]};
  s.position = n[0] * s.origin[0] + n[1] * s.origin[1] + n[2] * s.origin[2];
  // (a segmentation's 0/1 are labels, never rescaled)
  std::vector<detail::Rescale> rescale = h.bits_allocated == 1 ? std::vector<detail::Rescale>{{}} : h.rescale;
  if (!h.frame_positions.empty()) IFO_TRY_STATUS(order_frames(h, n, rescale, s));
  // One rescale for the slice; frames rescaled differently (enhanced MR) are rescaled here, to float.
  const bool uniform = std::all_of(rescale.begin(), rescale.end(), [&](const detail::Rescale& x) {
    return x.slope == rescale.front().slope && x.intercept == rescale.front().intercept;
  });
  if (uniform) {
    s.rescale = rescale.front();
  } else {
    scene::Volume tmp;
    tmp.type = scene::VoxelType::F32;
    tmp.data.resize(static_cast<size_t>(pixels * 4));
    const uint64_t per_frame = pixels / h.frames;
    const size_t now = size_t(detail::sample_bytes(s.sample));  // (a colour image's luminance is float)
    for (unsigned k = 0; k < h.frames; ++k)
      detail::decode_samples(tmp, k * per_frame, s.pixels.data() + size_t(k * per_frame) * now, per_frame, s.sample,
                             false, rescale[k]);
    s.pixels.assign(tmp.data.begin(), tmp.data.end());
    s.sample = detail::Sample::F32;
    s.rescale = {};
  }
  return s;
}

}  // namespace interfero::io::dicom
