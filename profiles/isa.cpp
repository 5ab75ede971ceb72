#include "profiles/isa.h"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tvac::profiles {
namespace {

constexpr double kG0 = 9.80665;   // m/s^2, standard gravity
constexpr double kR = 287.05287;  // J/(kg K), specific gas constant of air (ISO 2533)
constexpr double kEarthRadiusM = 6356766.0;

struct Layer {
  double base_m;
  double base_k;
  double lapse_k_per_m;
};

constexpr std::array<Layer, 7> kLayers = {{
    {0.0, 288.15, -6.5e-3},
    {11000.0, 216.65, 0.0},
    {20000.0, 216.65, 1.0e-3},
    {32000.0, 228.65, 2.8e-3},
    {47000.0, 270.65, 0.0},
    {51000.0, 270.65, -2.8e-3},
    {71000.0, 214.65, -2.0e-3},
}};

double layerPressure(const Layer& l, double p_base, double h_m) {
  const double dh = h_m - l.base_m;
  if (l.lapse_k_per_m == 0.0) return p_base * std::exp(-kG0 * dh / (kR * l.base_k));
  const double t = l.base_k + l.lapse_k_per_m * dh;
  return p_base * std::pow(l.base_k / t, kG0 / (kR * l.lapse_k_per_m));
}

}  // namespace

AtmosphereState isaAtGeopotential(double h_m) {
  if (!(h_m >= kIsaBottomGeopotentialM && h_m <= kIsaTopGeopotentialM)) {
    throw std::out_of_range("ISA is defined from -5 km to 84.852 km geopotential, got " +
                            std::to_string(h_m) + " m");
  }
  double p_base = kIsaSeaLevelPressurePa;
  std::size_t i = 0;
  while (i + 1 < kLayers.size() && h_m >= kLayers[i + 1].base_m) {
    p_base = layerPressure(kLayers[i], p_base, kLayers[i + 1].base_m);
    ++i;
  }
  const Layer& l = kLayers[i];
  AtmosphereState s;
  s.temperature_k = l.base_k + l.lapse_k_per_m * (h_m - l.base_m);
  s.pressure_pa = layerPressure(l, p_base, h_m);
  s.density_kg_m3 = s.pressure_pa / (kR * s.temperature_k);
  return s;
}

double geopotentialFromGeometric(double z_m) { return kEarthRadiusM * z_m / (kEarthRadiusM + z_m); }

AtmosphereState isaAtGeometric(double z_m) {
  return isaAtGeopotential(geopotentialFromGeometric(z_m));
}

}  // namespace tvac::profiles
