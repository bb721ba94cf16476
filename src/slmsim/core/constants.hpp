#pragma once
// Physical constants (SI).
namespace slmsim::constants {
inline constexpr double pi = 3.14159265358979323846;
inline constexpr double speed_of_light = 299792458.0;       // m/s
inline constexpr double stefan_boltzmann = 5.670374419e-8;  // W/(m^2 K^4)
inline constexpr double standard_gravity = 9.80665;         // m/s^2
}  // namespace slmsim::constants
