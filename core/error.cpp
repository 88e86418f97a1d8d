#include "core/error.h"

namespace cylpose {
namespace {

std::string Compose(std::string_view source, std::string_view field, std::string_view what) {
  std::string message(source);
  if (!field.empty()) message.append(": ").append(field);
  message.append(": ").append(what);
  return message;
}

}  // namespace

InputError::InputError(std::string_view source, std::string_view field, std::string_view what)
    : std::runtime_error(Compose(source, field, what)),
      source_(source),
      field_(field),
      problem_(what) {}

}  // namespace cylpose
