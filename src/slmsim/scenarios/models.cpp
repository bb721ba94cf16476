#include "slmsim/scenarios/models.hpp"

namespace slmsim::scenarios {

const std::string& models_table() {
  static const std::string table =
      R"(part        key                              keyword            description
----        ---                              -------            -----------
scenario    kind                             powder_bed         drop a polydisperse powder into a container and settle it (thesis §3.5)
scenario    kind                             absorptivity       effective absorptivity of a settled bed with multiple reflections (rays)
scenario    kind                             laser_dem          laser processing of a bed with the thermal DEM (thesis §3.6, Fig. 8)
scenario    kind                             otm_thermal        meshfree OTM thermal solver with LME shape functions (thesis §4)
source      source                           rays               ray tracer: ray sets, reduced speed (eq. 11), reflection on spheres (eq. 42-48)
source      source                           volumetric         Gaussian Beer-Lambert volume source (eq. 5-9), volume correction (eq. 10)
reflectance rays.reflectance                 zohdi              Zohdi's R(theta; n, mu) (eq. 48, docs/reference.md §1.1)
reflectance rays.reflectance                 static             constant reflectance R
reflectance rays.reflectance                 fresnel            Fresnel with a complex refractive index n + i kappa
conduction  thermal.law                      thesis             Q = A k (T_j - T_i)/d, A the intersection circle (eq. 38-40)
conduction  thermal.law                      batchelor_obrien   H = 4 a k_i k_j/(k_i + k_j) (constriction resistance)
conduction  thermal.law                      liggghts           H = 4 k_i k_j/(k_i + k_j) sqrt(A)
thermal     thermal.integrator               trapezoidal        iterative trapezoidal rule on the enthalpy (eq. 41, typo corrected)
thermal     thermal.integrator               explicit_euler     first-order explicit update
mode        mode                             thermal            fixed particle positions (thesis demonstration)
mode        mode                             thermo_mechanical  staggered DEM each step, E(T) softens hot particles
normal      (always)                         hertz              F = 4/3 E* sqrt(R*) d^1.5 (eq. 20-21)
damping     contact.damping                  thesis             d = 2 zeta sqrt(2 E* m* a), a = sqrt(R* d) (eq. 22 corrected); e depends on zeta only
damping     contact.damping                  tsuji              d = sqrt2 alpha(e) sqrt(m* k_n), from a target restitution (Tsuji 1992)
damping     contact.damping                  none               elastic Hertz contact
tangential  contact.tangential_velocity      contact_point      friction-limited viscous force from the contact-point velocity incl. rotation
tangential  contact.tangential_velocity      translational      the thesis's variant: translational relative velocity only (eq. 28-30)
walls       container.walls                  planes             analytic planar walls of an open box (fast default)
walls       container.walls                  particles          static wall particles, as in the thesis (§3.2)
radii       powder.distribution              uniform            uniform in [r_min, r_max] (thesis)
radii       powder.distribution              normal             truncated normal (mean, sigma)
radii       powder.distribution              lognormal          truncated log-normal (mean, sigma) or from d10/d50/d90
material    material.preset                  iron               pure Fe, tables of c_p(T), k(T), E(T); latent heats (docs/materials.md §1)
material    material.preset                  316L               AISI 316L after Kim 1975 / Pichler 2022 (docs/materials.md §3)
integrator  (always)                         gear5              5-value Gear predictor-corrector, c = (19/90, 3/4, 1, 1/2, 1/12) (eq. 12-14, 31-34)
)";
  return table;
}

}  // namespace slmsim::scenarios
