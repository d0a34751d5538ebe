#include <interfero/core/error.hpp>

namespace interfero {

void check_failed(const char* expr, const std::string& message, const char* file, int line) {
  throw Failure(internal_error(fmt::format("internal check failed: {} ({}) at {}:{}", message, expr, file, line)));
}

}  // namespace interfero
