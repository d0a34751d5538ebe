// A mode built against ABI version 1 (channels from a closed set, names in fixed-size fields): the
// host must refuse it, naming both versions.
#include <interfero/plugin/mode_abi.h>

extern "C" IFO_MODE_EXPORT const IfoModeTable* interfero_mode_entry(uint32_t) {
  static IfoModeTable t{};
  t.abi_version = 1;
  t.struct_size = sizeof(IfoModeTable);
  t.name = "oldabi";
  t.id = "org.interfero.test.oldabi";
  return &t;
}
