#pragma once
// Settings of kind = "otm_thermal" (meshfree OTM thermal solver; thesis §4), parsed in otm_settings.cpp.
namespace slmsim::io {

class TomlReader;
struct Scenario;

struct OtmThermalSettings {
  // Filled in by read_otm_thermal (see docs/otm.md for the keys).
  double end_time = 1e-3;
};

void read_otm_thermal(TomlReader& root, Scenario& scenario);

}  // namespace slmsim::io
