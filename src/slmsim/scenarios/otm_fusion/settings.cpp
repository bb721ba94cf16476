#include "slmsim/scenarios/otm_fusion/settings.hpp"

#include <fmt/format.h>

#include "slmsim/io/read_otm.hpp"
#include "slmsim/io/read_surface_fluxes.hpp"
#include "slmsim/io/readers.hpp"
#include "slmsim/io/solver_settings.hpp"
#include "slmsim/io/toml_reader.hpp"

namespace slmsim::io {

void read_otm_fusion_mechanics(TomlReader& root, OtmFusionSettings& f) {
  OtmThermalSettings& o = f.base;
  // Process physics on the surface points (issue 18, docs/otm_surface_fluxes.md); before [mechanics],
  // whose remove_vaporised default depends on evaporation. Needs the material (read_otm_geometry).
  read_surface_fluxes(root, o.material, o.generator.initial_temperature, f.tm.surface_fluxes);
  const bool evaporation = f.tm.surface_fluxes.evaporation;
  {
    auto m = root.table("mechanics");
    otm::MechanicsParameters& p = f.mechanics;
    p = otm::mechanics_parameters(o.material);
    // Softened solid (like the DEM's youngs_modulus_scale): the solid's elastic strains are not a result
    // of the fusion study, and E/1000 (2e8 Pa) is still ~1e3 × the capillary pressure γ/a of a 20 µm
    // particle, so the solid keeps its shape; full stiffness makes Newton fail where points melt
    // between stiff solid ones (docs/otm_mechanics.md).
    const double scale =
        m.positive("stiffness_scale", 1.0,
                   "(factor on the solid's shear and bulk moduli and the liquid's bulk modulus)");
    p.shear_modulus *= scale;
    p.bulk_modulus *= scale;
    p.liquid_bulk_modulus *= scale;
    p.viscosity =
        m.positive("viscosity", p.viscosity, "Pa s (liquid; default: liquid iron, docs/materials.md §2)");
    p.viscosity_activation =
        m.non_negative("viscosity_activation", p.viscosity_activation,
                       "K (B of η(Θ) = η 10^{B(1/Θ − 1/Θ_m)}, η the viscosity at melting; 0: constant η)");
    if (!m.boolean("temperature_dependent_moduli", true)) p.modulus_factor = material::Table(1.0);
    p.liquid_bulk_modulus = m.positive("liquid_bulk_modulus", p.liquid_bulk_modulus,
                                       "Pa (weakly compressible liquid; default: the solid's)");
    p.expansion = m.non_negative("expansion", p.expansion, "1/K (linear thermal expansion α)");
    p.surface_tension =
        m.non_negative("surface_tension", p.surface_tension, "N/m (γ₀ at surface_tension_temperature)");
    p.surface_tension_slope = m.number("surface_tension_slope", p.surface_tension_slope, "N/(m K) (dγ/dΘ)");
    // With the explicit Marangoni traction the surface energy holds γ at γ₀: its variation would count
    // the tangential stress ∇_sγ a second time (docs/theory.md §9, measured in otm_surface_fluxes.md).
    p.isothermal_surface_energy = f.tm.surface_fluxes.marangoni;
    p.reference_temperature =
        m.positive("reference_temperature", o.generator.initial_temperature,
                   "K (stress-free temperature of the solid; default: the initial one)");
    f.surface_tension = m.boolean("surface_tension_enabled", true);
    if (!f.surface_tension && f.tm.surface_fluxes.any())
      m.fail("surface_tension_enabled",
             "must be true when a [surface_physics] model is on (its surface points and areas are those "
             "of the surface energy)");
    f.surface.threshold = m.positive("surface_threshold", f.surface.threshold,
                                     "(|centroid offset|/h above which a point is on the surface)");
    f.tm.stabilisation = m.non_negative("stabilisation", 0.05, "(β of the hourglass control; 0: off)");
    f.tm.thermal_stabilisation =
        m.non_negative("thermal_stabilisation", 1.0, "(β of the thermal hourglass control; 0: off)");
    f.tm.gravity = m.vec3("gravity", {0, 0, -9.81});
    f.tm.deposit_mass_fraction = m.non_negative(
        "deposit_mass_fraction", 0.1,
        "(laser power to a node in proportion to min(1, M_a / (this × mean nodal mass)); 0: plain N_a)");
    f.fix_bottom_displacement = m.boolean("fix_bottom_displacement", true);
    f.tm.rebuild_shape_functions = m.boolean("rebuild_shape_functions", true);
    // Vaporised points leave the body, as vaporised DEM particles do (docs/theory.md §7).
    // With surface_physics.evaporation the points lose their mass gradually instead (and the bulk
    // enthalpy has no boiling window, so "vaporised enthalpy" would mean any point above Θ_b).
    f.tm.remove_vaporised = m.boolean("remove_vaporised", !evaporation);
    if (f.tm.remove_vaporised && evaporation)
      m.fail("remove_vaporised",
             "cannot be true with surface_physics.evaporation = true (the vapour leaves through the "
             "Langmuir flux; points under surface_physics.removal_mass_fraction of their mass are removed)");
    // Liquid points that leave their nodes' hull (detached spatter) are taken out (docs/theory.md §7).
    f.tm.eject_detached = m.boolean("eject_detached", true);
    f.tm.detach_distance = m.non_negative("detach_distance", 1.5,
                                          "(× h: with eject_detached, a liquid point farther than this from "
                                          "every other point is ejected; 0: off)");
    read_node_reseeding(m, f.tm,
                        "off");  // on_failure: re-seed before ejecting (not measured on the sweep yet)
    if (f.tm.remove_vaporised && !f.tm.rebuild_shape_functions)
      m.fail("remove_vaporised",
             "needs mechanics.rebuild_shape_functions = true (the removal rebuilds the LME "
             "functions); set one of them to false/true accordingly");
    if (m.has("rigid_below_z"))
      f.rigid_below_z =
          m.number("rigid_below_z", 0.0, "m: nodes with z ≤ this get u = 0 (a rigid bed); absent: off");
    m.finish();
  }
  {
    auto n = root.table("newton");
    read_newton_iteration(n, f.tm, 1e-7);
    f.tm.temperature_tolerance =
        n.positive("temperature_tolerance", 1e-4, "K (max |δΘ| at which Newton stops)");
    f.tm.linear_solver = n.choice("linear_solver", "sparse_lu") == "sparse_lu"
                             ? otm::TmLinearSolver::sparse_lu
                             : otm::TmLinearSolver::bicgstab_ilut;
    f.tm.mass_weighted_convergence = n.boolean("mass_weighted_convergence", true);
    f.tm.inactive_mass_fraction = n.non_negative(
        "inactive_mass_fraction", 0.01,
        "(nodes with lumped mass ≤ this × the mean carry no unknowns; 0: only massless nodes)");
    f.secant_on_retry = n.boolean("secant_on_retry", false);
    f.max_halvings = static_cast<int>(n.integer("max_halvings", 4, 0, 20));
    f.enlarge_increment = n.non_negative("enlarge_increment", 0.05,
                                         "(added to lme.enlarge when the smallest substep fails; 0: never)");
    f.max_enlarge = n.positive("max_enlarge", 1.5, "(largest lme.enlarge the failure handling may reach)");
    if (f.max_enlarge < o.lme.enlarge)
      n.fail("max_enlarge", fmt::format("must be at least lme.enlarge = {:g}", o.lme.enlarge));
    n.finish();
  }
}

void read_otm_fusion(TomlReader& root, const ScenarioScope& sc, OtmFusionSettings& f) {
  OtmThermalSettings& o = f.base;
  read_otm_geometry(root, o);
  read_otm_fusion_mechanics(root, f);
  read_otm_heating(root, sc, o);
  read_linear_solver(root, f.tm.linear);
  f.tm.thermal = true;
  f.tm.lme = o.lme;
}

}  // namespace slmsim::io
