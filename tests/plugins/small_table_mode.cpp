// A mode whose table is shorter than ABI version 1 requires.
#include <interfero/plugin/mode_abi.h>

extern "C" IFO_MODE_EXPORT const IfoModeTable* interfero_mode_entry(uint32_t) {
  static IfoModeTable t{};
  t.abi_version = IFO_MODE_ABI_VERSION;
  t.struct_size = 16;
  t.name = "smalltable";
  return &t;
}
