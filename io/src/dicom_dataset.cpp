#include "dicom_dataset.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include <spdlog/fmt/fmt.h>

namespace interfero::io::dicom {

namespace {

// The element structure walked before GDCM sees the bytes: Debian's GDCM trusts declared lengths
// (a 1 KB file declaring a 2.9 GB element makes it allocate that) and asserts on malformed file
// meta information (both found by fuzzing). Every defined length must fit inside its parent, every
// VR be a DICOM VR, undefined lengths only where the standard allows them, nesting bounded.
class ElementWalker {
 public:
  explicit ElementWalker(std::span<const std::byte> b, std::string name) : b_(b), name_(std::move(name)) {}

  // The end of the data set: the file's size, or where padding after the top-level Pixel Data
  // starts (GDCM is then given the bytes before it: Debian's aborts on some zero padding, e.g. 6 or
  // 7 bytes of it, and refuses text there, where other readers read the image).
  Result<DataSet> walk_file() {
    if (b_.size() < 132) return bad("shorter than the preamble");
    size_t pos = 132;
    // File meta information: group 0002, explicit VR little endian by the standard; old writers
    // wrote it in implicit VR, which GDCM reads too (an element whose VR bytes are not a VR).
    // GDCM reads the group by its declared length (0002,0000): it must end where the elements do.
    std::string ts;
    uint64_t group_end = 0;
    while (pos + 8 <= b_.size() && u16(pos, false) == 0x0002) {
      const uint16_t elem = u16(pos + 2, false);
      const char v0 = char(b_[pos + 4]), v1 = char(b_[pos + 5]);
      const bool implicit_meta = !is_vr(v0, v1);
      IFO_TRY(len, element_header(pos, !implicit_meta, false));
      if (len.length == kUndefined) return bad("a file meta element of undefined length");
      // A meta element in the wrong VR (old writers) is read by its length like any other: GDCM
      // reads such files, and where its meta reader asserts on one (fuzzing found some) that
      // happens in the decoder's process, as one error line. Only a sequence has no place here.
      if (!implicit_meta && v0 == 'S' && v1 == 'Q') return bad("a sequence in the file meta information");
      if (elem == 0x0000) {
        if (len.length != 4) return bad("a malformed meta group length");
        group_end = pos + 4 + uint64_t(u32(pos, false));
      }
      if (elem == 0x0010) ts = std::string(reinterpret_cast<const char*>(b_.data() + pos), len.length);
      pos += len.length;
    }
    if (group_end != 0 && group_end != pos) return bad("the file meta group length disagrees with its elements");
    if (pos >= b_.size()) return bad("no data set after the file meta information");
    while (!ts.empty() && (ts.back() == '\0' || ts.back() == ' ')) ts.pop_back();
    // (A deflated data set was inflated before this walk, its meta group rewritten.)
    if (ts == "1.2.840.10008.1.2.1.99") return input_error(fmt::format("{}: a deflated data set inside a deflated one", name_));
    // Without a transfer syntax GDCM guesses the byte order from the data (and then believes
    // lengths this walk never checked): a file must name one the standard defines.
    const bool known = ts == "1.2.840.10008.1.2" || ts == "1.2.840.10008.1.2.1" || ts == "1.2.840.10008.1.2.2" ||
                       ts.rfind("1.2.840.10008.1.2.4.", 0) == 0 || ts == "1.2.840.10008.1.2.5";
    if (!known) return bad(ts.empty() ? "no transfer syntax" : "an unknown transfer syntax '" + ts + "'");
    const bool explicit_vr = ts != "1.2.840.10008.1.2";
    const bool big = ts == "1.2.840.10008.1.2.2";
    // GDCM also switches byte order when the first tag looks swapped: it must not.
    if (b_.size() - pos >= 2) {
      const uint16_t g = u16(pos, big), swapped = __builtin_bswap16(g);
      if (g > 0x00ff && swapped <= 0x00ff && g != 0xfffe)
        return bad("the data set's byte order disagrees with its transfer syntax");
    }
    DataSet ds;
    ds.transfer_syntax = ts;
    ds.explicit_vr = explicit_vr;
    ds.big_endian = big;
    ds.encapsulated_syntax = ts.rfind("1.2.840.10008.1.2.4.", 0) == 0 || ts == "1.2.840.10008.1.2.5";
    IFO_TRY_STATUS(walk(pos, b_.size(), explicit_vr, big, 0, false, false, &ds.elements));
    ds.end = pos;
    return ds;
  }

 private:
  static constexpr uint32_t kUndefined = 0xffffffffu;
  struct Header {
    uint32_t length = 0;
    bool sequence = false;          // SQ (or undefined length in implicit VR)
    bool long_form = false;         // explicit VR with the 4-byte length
    bool implicit_content = false;  // UN of undefined length: its items are implicit VR little endian
  };

  static bool is_vr(char v0, char v1) {
    static const char* const kVrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD", "IS", "LO",
                                       "LT", "OB", "OD", "OF", "OL", "OV", "OW", "PN", "SH", "SL", "SQ",
                                       "SS", "ST", "SV", "TM", "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
    const char vr[2] = {v0, v1};
    return std::any_of(std::begin(kVrs), std::end(kVrs), [&](const char* k) { return k[0] == vr[0] && k[1] == vr[1]; });
  }
  std::span<const std::byte> b_;
  std::string name_;

  uint16_t u16(size_t at, bool big) const {
    uint16_t v;
    std::memcpy(&v, b_.data() + at, 2);
    return big ? __builtin_bswap16(v) : v;
  }
  uint32_t u32(size_t at, bool big) const {
    uint32_t v;
    std::memcpy(&v, b_.data() + at, 4);
    return big ? __builtin_bswap32(v) : v;
  }
  Error bad(const std::string& what) const {
    return input_error(fmt::format("{}: not a well-formed DICOM file ({})", name_, what));
  }

  // Reads the tag/VR/length header at pos, moves pos to the value, checks the length fits.
  Result<Header> element_header(size_t& pos, bool explicit_vr, bool big) const {
    if (b_.size() - pos < 8) return bad("truncated element header");
    Header h;
    if (!explicit_vr) {
      h.length = u32(pos + 4, big);
      pos += 8;
      h.sequence = h.length == kUndefined;
    } else {
      const char v0 = char(b_[pos + 4]), v1 = char(b_[pos + 5]);
      static const char* const kLong[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV", "UC", "UN", "UR", "UT", "UV"};
      const std::string vr{v0, v1};
      if (!is_vr(v0, v1)) return bad("an unknown VR");
      if (std::find(std::begin(kLong), std::end(kLong), vr) != std::end(kLong)) {
        if (b_.size() - pos < 12) return bad("truncated element header");
        h.length = u32(pos + 8, big);
        h.long_form = true;
        pos += 12;
      } else {
        h.length = u16(pos + 6, big);
        pos += 8;
      }
      h.sequence = vr == "SQ" || (h.length == kUndefined && vr == "UN");
      // A UN element of undefined length holds a sequence encoded in implicit VR little endian
      // (PS3.5 6.2.2), whatever the data set's transfer syntax.
      h.implicit_content = h.length == kUndefined && vr == "UN";
      if (h.length == kUndefined && vr != "SQ" && vr != "UN" && vr != "OB" && vr != "OW")
        return bad("undefined length on a " + vr + " element");
    }
    if (h.length != kUndefined && h.length > b_.size() - pos) return bad("an element longer than the file");
    return h;
  }

  // Sequences an image's attributes are read from. In implicit VR a sequence of defined length has
  // nothing that says it is one: these are walked as sequences there too (any other is skipped by
  // its length, as before).
  static bool known_sequence(uint32_t t) {
    switch (t) {
      case tag(0x5200, 0x9229): case tag(0x5200, 0x9230):  // shared and per-frame functional groups
      case tag(0x0020, 0x9113): case tag(0x0020, 0x9116):  // plane position, plane orientation
      case tag(0x0028, 0x9110): case tag(0x0028, 0x9145):  // pixel measures, pixel value transformation
        return true;
      default: return false;
    }
  }

  // Elements in [pos, end); with `until_delim`, stops after a sequence/item delimiter.
  // `fragments`: the items are encapsulated pixel data, skipped by length. `out` (null inside
  // fragments) receives the elements; a sequence's items go into its element.
  Status walk(size_t& pos, size_t end, bool explicit_vr, bool big, int depth, bool until_delim, bool fragments,
              Elements* out) {
    if (depth > 16) return bad("sequences nested deeper than 16");
    bool after_pixel_data = false;
    int64_t last_tag = -1;
    while (pos < end) {
      if (end - pos < 8) {
        if (depth == 0 && after_pixel_data) return Ok{};  // (a few bytes of padding)
        return bad("truncated element");
      }
      const uint16_t group = u16(pos, big), elem = u16(pos + 2, big);
      if (group == 0xfffe) {
        const uint32_t len = u32(pos + 4, big);
        pos += 8;
        if (elem == 0xe0dd || elem == 0xe00d) {
          if (until_delim) return Ok{};
          return bad("a delimiter outside a sequence");
        }
        if (elem != 0xe000) return bad("an unknown item tag");
        // An item of a sequence: its elements go to a new item of the sequence `out` belongs to.
        Elements* item = nullptr;
        if (!fragments && items_) item = &items_->emplace_back();
        if (len == kUndefined) {
          if (fragments) return bad("a pixel data fragment of undefined length");
          IFO_TRY_STATUS(walk_item(pos, end, explicit_vr, big, depth + 1, true, item));
          continue;
        }
        if (len > end - pos) return bad("an item longer than its sequence");
        if (!fragments) {
          size_t inner = pos;
          IFO_TRY_STATUS(walk_item(inner, pos + len, explicit_vr, big, depth + 1, false, item));
        }
        pos += len;
        continue;
      }
      // After the top-level Pixel Data, writers leave padding: zero bytes, or others whose VR is no
      // VR; the data set ends there (in implicit VR, zeros read as empty elements). An element
      // there with a VR is read as one: the (FFFC,FFFC) Data Set Trailing Padding, and (refused, as
      // anywhere) one whose length GDCM would believe beyond the file's end.
      if (depth == 0 && after_pixel_data && explicit_vr && !is_vr(char(b_[pos + 4]), char(b_[pos + 5]))) return Ok{};
      // Elements come in ascending tag order (PS3.5 7.1). One out of order is a damaged tag (what
      // fuzzing makes of a flipped byte) — or, after the top-level Pixel Data in implicit VR,
      // padding (zeros read as tag 0): the data set ends there.
      const uint32_t this_tag = tag(group, elem);
      if (int64_t(this_tag) <= last_tag) {
        if (depth == 0 && after_pixel_data) return Ok{};
        return bad(fmt::format("tags out of order: ({:04x},{:04x}) after ({:04x},{:04x})", group, elem, last_tag >> 16,
                               last_tag & 0xffff));
      }
      last_tag = this_tag;
      const char v0 = char(b_[pos + 4]), v1 = char(b_[pos + 5]);
      IFO_TRY(h, element_header(pos, explicit_vr, big));
      const bool pixel = group == 0x7fe0 && elem == 0x0010;
      if (depth == 0 && pixel) after_pixel_data = true;
      Element* e = nullptr;
      if (out) {
        e = &out->emplace_back();
        e->tag = tag(group, elem);
        if (explicit_vr) e->vr[0] = v0, e->vr[1] = v1;
        e->offset = pos;
        e->length = h.length == kUndefined ? 0 : h.length;
        e->encapsulated = pixel && h.length == kUndefined;
      }
      // (the element `e` points into `out`, which the walk below does not grow: it fills e->items)
      if (h.length == kUndefined) {
        // A sequence of items, or encapsulated pixel data, up to its delimiter.
        const bool ex = h.implicit_content ? false : explicit_vr, be = h.implicit_content ? false : big;
        IFO_TRY_STATUS(walk_sequence(pos, end, ex, be, depth + 1, true, pixel, e));
        continue;
      }
      if (h.length > end - pos) return bad("an element longer than its parent");
      if (h.sequence || (!explicit_vr && known_sequence(tag(group, elem)))) {
        size_t inner = pos;
        IFO_TRY_STATUS(walk_sequence(inner, pos + h.length, explicit_vr, big, depth + 1, false, false, e));
      }
      pos += h.length;
    }
    if (until_delim) return bad("a sequence without its delimiter");
    return Ok{};
  }

  // The items of the sequence element `e` (null: not recorded), which the walk appends to.
  std::vector<Elements>* items_ = nullptr;
  Status walk_sequence(size_t& pos, size_t end, bool explicit_vr, bool big, int depth, bool until_delim, bool fragments,
                       Element* e) {
    std::vector<Elements>* outer = items_;
    items_ = e && !fragments ? &e->items : nullptr;
    Status s = walk(pos, end, explicit_vr, big, depth, until_delim, fragments, nullptr);
    items_ = outer;
    return s;
  }
  // An item's own elements (null: not recorded).
  Status walk_item(size_t& pos, size_t end, bool explicit_vr, bool big, int depth, bool until_delim, Elements* item) {
    std::vector<Elements>* outer = items_;
    items_ = nullptr;
    Status s = walk(pos, end, explicit_vr, big, depth, until_delim, false, item);
    items_ = outer;
    return s;
  }
};


std::string unpadded(std::span<const std::byte> v) {
  std::string s(reinterpret_cast<const char*>(v.data()), v.size());
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  const auto first = s.find_first_not_of(' ');
  return first == std::string::npos ? std::string() : s.substr(first);
}

}  // namespace

Result<DataSet> walk_file(std::span<const std::byte> bytes, const std::string& name) {
  return ElementWalker(bytes, name).walk_file();
}

const Element* Attributes::find(uint32_t t) const {
  for (const Element& e : *elements_)
    if (e.tag == t) return &e;
  return nullptr;
}

Result<std::optional<uint16_t>> Attributes::us(uint32_t t, const char* what) const {
  const Element* e = find(t);
  if (!e || e->length == 0) return std::optional<uint16_t>{};
  if (e->length != 2 || !e->items.empty()) return input_error(fmt::format("{}: {} is malformed", name_, what));
  uint16_t v;
  std::memcpy(&v, bytes_.data() + e->offset, 2);
  return std::optional<uint16_t>{big_ ? __builtin_bswap16(v) : v};
}

std::optional<std::string> Attributes::text(uint32_t t) const {
  const Element* e = find(t);
  if (!e || e->length == 0 || !e->items.empty()) return std::nullopt;
  std::string s = unpadded(value(*e));
  if (s.empty()) return std::nullopt;
  return s;
}

Result<std::optional<std::vector<double>>> Attributes::numbers(uint32_t t, const char* what) const {
  const auto s = text(t);
  if (!s) return std::optional<std::vector<double>>{};
  std::vector<double> out;
  size_t at = 0;
  while (at <= s->size()) {
    const size_t next = std::min(s->find('\\', at), s->size());
    std::string part = s->substr(at, next - at);
    while (!part.empty() && (part.back() == ' ' || part.back() == '\0')) part.pop_back();
    const auto first = part.find_first_not_of(' ');
    part = first == std::string::npos ? std::string() : part.substr(first);
    char* end = nullptr;
    const double x = part.empty() ? 0.0 : std::strtod(part.c_str(), &end);
    if (part.empty() || end != part.c_str() + part.size() || !std::isfinite(x))
      return input_error(fmt::format("{}: {} '{}' is not a list of numbers", name_, what, *s));
    out.push_back(x);
    at = next + 1;
  }
  return std::optional<std::vector<double>>{std::move(out)};
}

std::optional<Attributes> Attributes::first_item(uint32_t t) const {
  const Element* e = find(t);
  if (!e || e->items.empty()) return std::nullopt;
  return Attributes(bytes_, e->items.front(), big_, name_);
}

std::vector<Attributes> Attributes::items(uint32_t t) const {
  std::vector<Attributes> out;
  if (const Element* e = find(t))
    for (const Elements& item : e->items) out.emplace_back(bytes_, item, big_, name_);
  return out;
}

}  // namespace interfero::io::dicom
