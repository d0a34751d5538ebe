#include <interfero/io/decode_cache.hpp>

#include <interfero/core/atomic_file.hpp>
#include <interfero/core/mapped_file.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <xxhash.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

namespace fs = std::filesystem;

namespace interfero::io {

namespace {

constexpr uint64_t kBlock = uint64_t(256) << 10;  // bytes a checksum covers
constexpr int kSampled = 16;                       // blocks checked at every open
constexpr char kSumMagic[8] = {'I', 'F', 'O', 'S', 'U', 'M', '0', '1'};

// XXH3 of the bytes at [offset, offset + n) of an open file (short reads: what is there).
uint64_t hash_range(int fd, uint64_t offset, size_t n) {
  std::vector<char> buf(n);
  const ssize_t got = ::pread(fd, buf.data(), n, off_t(offset));
  return XXH3_64bits(buf.data(), got > 0 ? size_t(got) : 0);
}

// The ".sum" beside a ".voxels": magic, the voxels' byte count, the block size, the whole file's
// hash, then one hash a block (all little-endian uint64 on the hosts Interfero builds for).
struct CacheSum {
  uint64_t bytes = 0, block = kBlock, whole = 0;
  std::vector<uint64_t> blocks;

  std::string encode() const {
    std::string out(kSumMagic, 8);
    auto put = [&](uint64_t x) { out.append(reinterpret_cast<const char*>(&x), 8); };
    put(bytes), put(block), put(whole);
    for (uint64_t b : blocks) put(b);
    return out;
  }
  static Result<CacheSum> read(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return input_error(fmt::format("{}: its checksum file is missing", file.string()));
    std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CacheSum c;
    if (s.size() < 32 || std::memcmp(s.data(), kSumMagic, 8) != 0)
      return input_error(fmt::format("{}: not a checksum file", file.string()));
    std::memcpy(&c.bytes, s.data() + 8, 8);
    std::memcpy(&c.block, s.data() + 16, 8);
    std::memcpy(&c.whole, s.data() + 24, 8);
    if (c.block == 0 || (s.size() - 32) % 8 || (s.size() - 32) / 8 != (c.bytes + c.block - 1) / c.block)
      return input_error(fmt::format("{}: a damaged checksum file", file.string()));
    c.blocks.resize((s.size() - 32) / 8);
    std::memcpy(c.blocks.data(), s.data() + 32, s.size() - 32);
    return c;
  }
};

fs::path sum_path(const fs::path& voxels) { return voxels.string() + ".sum"; }

// Hashes the bytes as they are written: every block's and the whole stream's.
class BlockHasher {
 public:
  BlockHasher() : whole_(XXH3_createState()), part_(XXH3_createState()) {
    XXH3_64bits_reset(whole_);
    XXH3_64bits_reset(part_);
  }
  ~BlockHasher() {
    XXH3_freeState(whole_);
    XXH3_freeState(part_);
  }
  BlockHasher(const BlockHasher&) = delete;
  BlockHasher& operator=(const BlockHasher&) = delete;
  void add(const std::byte* p, size_t n) {
    XXH3_64bits_update(whole_, p, n);
    while (n > 0) {
      const size_t take = std::min<size_t>(n, kBlock - in_block_);
      XXH3_64bits_update(part_, p, take);
      p += take, n -= take, in_block_ += take, sum_.bytes += take;
      if (in_block_ == kBlock) close_block();
    }
  }
  CacheSum finish() {
    if (in_block_ > 0) close_block();
    sum_.whole = XXH3_64bits_digest(whole_);
    return sum_;
  }

 private:
  void close_block() {
    sum_.blocks.push_back(XXH3_64bits_digest(part_));
    XXH3_64bits_reset(part_);
    in_block_ = 0;
  }
  XXH3_state_t* whole_;
  XXH3_state_t* part_;
  size_t in_block_ = 0;
  CacheSum sum_;
};

// Checks `voxels` against its sum: every block, or the first, the last and random others.
Status check_blocks(const fs::path& voxels, const CacheSum& sum, bool full) {
  const int fd = ::open(voxels.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return input_error(fmt::format("{}: cannot be opened ({})", voxels.string(), std::strerror(errno)));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || uint64_t(st.st_size) != sum.bytes) {
    ::close(fd);
    return input_error(fmt::format("{}: {} bytes where its checksum file says {}", voxels.string(), uint64_t(st.st_size), sum.bytes));
  }
  const size_t n = sum.blocks.size();
  std::vector<size_t> which;
  if (full || n <= size_t(kSampled)) {
    for (size_t i = 0; i < n; ++i) which.push_back(i);
  } else {
    std::random_device rd;
    std::mt19937_64 rng((uint64_t(rd()) << 32) ^ rd());
    which = {0, n - 1};
    while (which.size() < size_t(kSampled)) which.push_back(size_t(rng() % n));
  }
  Status result = Ok{};
  XXH3_state_t* whole = full ? XXH3_createState() : nullptr;
  if (whole) XXH3_64bits_reset(whole);
  std::vector<char> buf(kBlock);
  for (size_t i : which) {
    const uint64_t off = uint64_t(i) * sum.block;
    const size_t len = size_t(std::min<uint64_t>(sum.block, sum.bytes - off));
    const ssize_t got = ::pread(fd, buf.data(), len, off_t(off));
    if (got != ssize_t(len) || XXH3_64bits(buf.data(), len) != sum.blocks[i]) {
      result = input_error(fmt::format("{}: block {} of {} ({} KiB at byte {}) differs from its checksum", voxels.string(), i, n,
                                       sum.block >> 10, off));
      break;
    }
    if (whole) XXH3_64bits_update(whole, buf.data(), len);
  }
  if (whole) {
    if (result && XXH3_64bits_digest(whole) != sum.whole)
      result = input_error(fmt::format("{}: its whole-file checksum differs", voxels.string()));
    XXH3_freeState(whole);
  }
  ::close(fd);
  return result;
}

}  // namespace

fs::path default_cache_dir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return fs::path(x) / "interfero";
  if (const char* h = std::getenv("HOME"); h && *h) return fs::path(h) / ".cache" / "interfero";
  return fs::path("/tmp/interfero-cache");
}

uint64_t cache_hash(std::string_view s, uint64_t h) {
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string file_identity(const fs::path& file) {
  std::error_code ec;
  const std::string abs = fs::absolute(file, ec).string();
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return abs + "|missing";
  std::string id = fmt::format("{}|{}|{}|{}|{}.{:09}|{}.{:09}", abs, uint64_t(st.st_dev), uint64_t(st.st_ino),
                               uint64_t(st.st_size), int64_t(st.st_mtim.tv_sec), int64_t(st.st_mtim.tv_nsec),
                               int64_t(st.st_ctim.tv_sec), int64_t(st.st_ctim.tv_nsec));
  if (S_ISREG(st.st_mode)) {
    const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd >= 0) {
      // Its first 64 KiB (every header Interfero reads begins there) and 8 blocks spread over it.
      const uint64_t size = uint64_t(st.st_size);
      id += fmt::format("|{:016x}", hash_range(fd, 0, 64 << 10));
      for (int k = 1; k <= 8 && size > (64 << 10); ++k) id += fmt::format("|{:016x}", hash_range(fd, size / 9 * uint64_t(k), 4096));
      ::close(fd);
    }
  }
  return id;
}

fs::path cache_path(const CacheKey& key, const scene::Volume& v, const fs::path& cache_dir, const std::string& tag,
                    const std::string& suffix) {
  std::string text;
  for (const auto& f : key.files) text += file_identity(f) + "|";
  const uint64_t h = cache_hash(fmt::format("{}{}x{}x{}|{}|{}|{}", text, v.dims[0], v.dims[1], v.dims[2],
                                            scene::voxel_type_name(v.type), tag, key.params));
  const std::string name = key.files.empty() ? std::string("volume") : key.files.front().filename().string();
  return cache_dir / fmt::format("{}-{:016x}{}{}{}", name, h, tag.empty() ? "" : ".", tag, suffix);
}

Status check_cache_room(const fs::path& cache_dir, uint64_t bytes, const std::string& what) {
  constexpr uint64_t kMargin = uint64_t(1) << 30;
  // (the folder may not exist yet: its nearest existing ancestor is on the same disk)
  fs::path probe = fs::absolute(cache_dir);
  std::error_code ec;
  while (!fs::exists(probe, ec) && probe.has_parent_path() && probe != probe.parent_path()) probe = probe.parent_path();
  struct statvfs sv {};
  if (::statvfs(probe.c_str(), &sv) != 0) return Ok{};  // (nothing to measure against: the write itself reports a full disk)
  const uint64_t free = uint64_t(sv.f_bavail) * uint64_t(sv.f_frsize);
  if (bytes > free || free - bytes < kMargin)
    return input_error(fmt::format("{}: {:.1f} GB of voxels to decode into the cache {}, whose disk has {:.1f} GB free "
                                   "(at least 1 GiB must stay free)",
                                   what, double(bytes) / 1e9, cache_dir.string(), double(free) / 1e9));
  return Ok{};
}

Status verify_cache_file(const fs::path& voxels, bool full) {
  IFO_TRY(sum, CacheSum::read(sum_path(voxels)));
  return check_blocks(voxels, sum, full);
}

Result<scene::Volume> decode_through_cache(const CacheKey& key, scene::Volume v, const SliceDecoder& decode,
                                           const fs::path& cache_dir, std::vector<std::string>* notes,
                                           const std::string& tag) {
  std::error_code ec;
  const fs::path source = key.files.empty() ? fs::path("the volume") : key.files.front();
  const uint64_t slice = uint64_t(v.dims[0]) * uint64_t(v.dims[1]) * scene::voxel_type_size(v.type);
  const uint64_t bytes = slice * uint64_t(v.dims[2]);
  const fs::path cached = cache_path(key, v, cache_dir, tag, ".voxels");
  bool whole = false;
  double check_ms = 0;
  if (fs::exists(cached, ec)) {
    const auto c0 = std::chrono::steady_clock::now();
    auto sum = CacheSum::read(sum_path(cached));
    Status ok = sum ? (sum->bytes == bytes ? check_blocks(cached, *sum, false)
                                           : Status(input_error(fmt::format("{}: the wrong size", cached.string()))))
                    : Status(sum.error());
    check_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - c0).count();
    if (ok) whole = true;
    else spdlog::warn("{}: its decode cache does not match its checksum ({}): decoded again", source.string(), ok.error().message);
  }
  if (!whole) {
    IFO_TRY_STATUS(check_cache_room(cache_dir, bytes, source.string()));
    fs::create_directories(cache_dir, ec);
    const auto t0 = std::chrono::steady_clock::now();
    IFO_TRY(out, AtomicFile::create(cached));
    BlockHasher hasher;
    std::vector<std::byte> buf(slice);
    for (int64_t z = 0; z < v.dims[2]; ++z) {
      IFO_TRY_STATUS(decode(z, buf.data()));
      hasher.add(buf.data(), buf.size());
      if (Status s = out.write(buf); !s)
        return input_error(fmt::format("{}: its decode cache {} cannot be written: {}", source.string(), cached.string(),
                                       s.error().message));
    }
    // The sum first: a voxels file never stands without the sum it was written with.
    if (Status s = write_file_atomically(sum_path(cached), hasher.finish().encode()); !s) return s.error();
    if (Status s = out.commit(); !s)
      return input_error(fmt::format("{}: its decode cache {} cannot be written: {}", source.string(), cached.string(),
                                     s.error().message));
    if (notes)
      notes->push_back(fmt::format("decoded once into {} ({:.0f} MiB, {:.1f} s); mapped from there", cached.string(),
                                   double(bytes) / (1 << 20),
                                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()));
  } else if (notes) {
    notes->push_back(fmt::format("mapped from its decode cache {} (its checksums sampled in {:.1f} ms)", cached.string(), check_ms));
  }
  IFO_TRY(mapping, MappedFile::open(cached));
  v.data = {};
  v.mapped = std::move(mapping);
  v.mapped_offset = 0;
  return v;
}

Status write_checked_json(const fs::path& file, const std::string& json) {
  const nlohmann::json j = {{"xxh3", fmt::format("{:016x}", XXH3_64bits(json.data(), json.size()))}, {"content", json}};
  return write_file_atomically(file, j.dump());
}

Result<std::string> read_checked_json(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return input_error(fmt::format("{}: cannot be read", file.string()));
  const auto j = nlohmann::json::parse(in, nullptr, false);
  if (!j.is_object() || !j.contains("xxh3") || !j["xxh3"].is_string() || !j.contains("content") || !j["content"].is_string())
    return input_error(fmt::format("{}: not a cache file with a checksum", file.string()));
  const std::string content = j["content"].get<std::string>();
  if (j["xxh3"].get<std::string>() != fmt::format("{:016x}", XXH3_64bits(content.data(), content.size())))
    return input_error(fmt::format("{}: its content differs from its checksum", file.string()));
  return content;
}

}  // namespace interfero::io
