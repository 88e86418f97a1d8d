#pragma once
// Errors that cross cylpose's boundaries.
//
// InputError is bad input from outside: a file, a field of it, a parameter. Its message is one
// line that names where the problem is and what it is, "<source>: <field>: <what>", so that the
// command line can print it as is and exit with code 2. Violated internal invariants are bugs,
// not input errors, and use assertions instead.

#include <stdexcept>
#include <string>
#include <string_view>

namespace cylpose {

class InputError : public std::runtime_error {
 public:
  // `source` is a file path or another name for where the input came from ("<string>", a model
  // name); `field` is the element inside it (a line, a JSON key, a URDF element); may be empty.
  InputError(std::string_view source, std::string_view field, std::string_view what);

  const std::string& source() const { return source_; }
  const std::string& field() const { return field_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string source_;
  std::string field_;
  std::string problem_;
};

}  // namespace cylpose
