#pragma once
// A DICOM data set as our own element walk reads it (private to io/): every element's tag, VR and
// where its value lies in the file, sequences with their items. The walk checks the structure
// (lengths inside their parents, VRs, where undefined lengths may be, nesting) before anything
// interprets a value; the accessors read the few attributes an image needs, in the data set's
// byte order. Values are spans of the file's bytes: the file must outlive the data set.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>

namespace interfero::io::dicom {

constexpr uint32_t tag(uint16_t group, uint16_t element) { return uint32_t(group) << 16 | element; }

struct Element;
using Elements = std::vector<Element>;

struct Element {
  uint32_t tag = 0;
  char vr[2] = {0, 0};    // as written; {0, 0} in implicit VR
  size_t offset = 0;      // the value's first byte in the file
  uint64_t length = 0;    // the value's bytes (defined lengths only)
  bool encapsulated = false;   // pixel data of undefined length: fragments (a compressed syntax)
  std::vector<Elements> items;  // a sequence's items
};

// The elements of one data set (the top level, or one item of a sequence), with the file's bytes
// and byte order to read their values.
class Attributes {
 public:
  Attributes(std::span<const std::byte> bytes, const Elements& elements, bool big, std::string name)
      : bytes_(bytes), elements_(&elements), big_(big), name_(std::move(name)) {}

  const Element* find(uint32_t t) const;
  bool has(uint32_t t) const { return find(t) != nullptr; }
  std::span<const std::byte> value(const Element& e) const { return bytes_.subspan(e.offset, size_t(e.length)); }

  // An unsigned short (US, VM 1): absent or empty is nothing; any other length is an error.
  Result<std::optional<uint16_t>> us(uint32_t t, const char* what) const;
  // A text value (CS, UI, IS, DS, ...) without its padding (spaces, NUL); nothing when absent or empty.
  std::optional<std::string> text(uint32_t t) const;
  // The numbers of a DS or IS value ("a\\b\\c"); nothing when absent or empty, an error when any
  // part is not a finite number.
  Result<std::optional<std::vector<double>>> numbers(uint32_t t, const char* what) const;
  // The first item of a sequence, and all of them.
  std::optional<Attributes> first_item(uint32_t t) const;
  std::vector<Attributes> items(uint32_t t) const;

  bool big_endian() const { return big_; }
  const std::string& name() const { return name_; }

 private:
  std::span<const std::byte> bytes_;
  const Elements* elements_;
  bool big_;
  std::string name_;
};

struct DataSet {
  std::string transfer_syntax;  // the UID, unpadded
  bool explicit_vr = true;
  bool big_endian = false;
  bool encapsulated_syntax = false;  // a compressed transfer syntax (JPEG, JPEG-LS, JPEG 2000, RLE)
  size_t end = 0;                    // where the data set ends (the file's size, or where padding starts)
  Elements elements;                 // the top level
};

// Walks the file (preamble and "DICM" first, then the file meta group, then the data set) and
// returns its structure, or one error naming `name` and what is malformed.
Result<DataSet> walk_file(std::span<const std::byte> bytes, const std::string& name);

}  // namespace interfero::io::dicom
