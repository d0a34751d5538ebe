// A mode built against a future ABI: the host must refuse it, naming both versions.
#include <interfero/plugin/mode_abi.h>

extern "C" IFO_MODE_EXPORT const IfoModeTable* interfero_mode_entry(uint32_t) {
  static IfoModeTable t{};
  t.abi_version = 99;
  t.struct_size = sizeof(IfoModeTable);
  t.name = "badabi";
  t.id = "org.interfero.test.badabi";
  return &t;
}
