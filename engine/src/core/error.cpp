#include <interfero/core/error.hpp>

namespace interfero {

void check_failed(const char* expr, const std::string& message, std::source_location where) {
  throw Failure(internal_error(fmt::format("internal check failed: {} ({}) at {}:{}", message, expr,
                                           where.file_name(), where.line())));
}

}  // namespace interfero
