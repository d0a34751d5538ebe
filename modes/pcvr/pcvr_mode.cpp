#include "pcvr_mode.hpp"

IFO_EXPORT_MODE(interfero::modes::PcvrMode<false>, "pcvr", "org.interfero.pcvr", "Phase-contrast volume rendering", "1.0")
