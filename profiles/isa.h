#pragma once
/// International Standard Atmosphere (ISO 2533:1975, identical to the U.S. Standard Atmosphere
/// 1976 below 86 km): temperature, pressure and density from the surface to 84.852 km
/// geopotential altitude.
///
/// Within a layer with base H_b, T_b, p_b and lapse rate L:
///     T = T_b + L (H - H_b)
///     p = p_b (T_b / T)^(g0 / (R L))          for L != 0
///     p = p_b exp(-g0 (H - H_b) / (R T_b))     for L == 0
/// Geometric altitude z maps to geopotential H = r0 z / (r0 + z), r0 = 6 356 766 m.

namespace tvac::profiles {

struct AtmosphereState {
  double temperature_k = 0.0;
  double pressure_pa = 0.0;
  double density_kg_m3 = 0.0;
};

inline constexpr double kIsaSeaLevelPressurePa = 101325.0;
inline constexpr double kIsaSeaLevelTemperatureK = 288.15;
inline constexpr double kIsaTopGeopotentialM = 84852.0;
inline constexpr double kIsaBottomGeopotentialM = -5000.0;

/// Throws std::out_of_range outside [-5 km, 84.852 km] geopotential.
AtmosphereState isaAtGeopotential(double geopotential_m);
AtmosphereState isaAtGeometric(double geometric_m);
double geopotentialFromGeometric(double geometric_m);

}  // namespace tvac::profiles
