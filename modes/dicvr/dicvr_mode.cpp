#include "dicvr_mode.hpp"

IFO_EXPORT_MODE(interfero::modes::DicvrMode<false>, "dicvr", "org.interfero.dicvr",
                "Differential-interference-contrast volume rendering", "1.0")
