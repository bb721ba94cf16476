#pragma once
#include <string>
namespace slmsim::scenarios {
/// The checked-in table of every model with its keyword and a one-line description.
const std::string& models_table();
}  // namespace slmsim::scenarios
