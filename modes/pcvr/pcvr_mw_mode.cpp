// PCVR-MW: PCVR with the wavelength interpolated over the screen from control points.
#include "pcvr_mode.hpp"

IFO_EXPORT_MODE(interfero::modes::PcvrMode<true>, "pcvr-mw", "org.interfero.pcvr-mw",
                "Phase-contrast volume rendering, multi-wavelength", "1.0")
