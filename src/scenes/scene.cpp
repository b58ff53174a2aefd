// Scene: the factory and the parts every scene shares (see include/ngf/scenes/scene.hpp).
#include "ngf/scenes/scene.hpp"

#include <fmt/core.h>

#include "factories.hpp"

namespace ngf {

std::string GridSize::name() const { return two_d() ? fmt::format("{}x{}", nx, ny) : fmt::format("{} cells", nx); }

std::unique_ptr<Scene> Scene::create(const CaseConfig& c) {
  switch (c.scene) {
    case SceneKind::planar_shear: return make_planar_shear(c);
    case SceneKind::annular: return make_annular(c);
    case SceneKind::chute: return make_chute(c);
    case SceneKind::split_bottom: return make_split_bottom(c);
  }
  throw std::logic_error("Scene::create: unknown scene");
}

ResolvedValues Scene::resolved() const {
  if (c_.initial.g) return {};
  return {{"initial.g", initial_g(specify(grid(), c_.form))}};
}

bool Scene::uniform_start() const {
  switch (c_.initial.kind) {
    case InitialKind::uniform: return true;
    case InitialKind::estimate: return false;
    case InitialKind::automatic:
    case InitialKind::file:  // (the Simulation starts from the file's state; this is the fallback guess)
      return c_.mode != Mode::steady;
  }
  return false;
}

std::string Scene::uniform_desc(double g) { return fmt::format("uniform g = {:.3g} 1/s", g); }

OnsetAnalysis Scene::onset_analysis(const GridSize& /*g*/) const {
  OnsetAnalysis a;
  a.why_not = fmt::format("the {} scene is driven at a prescribed speed, so it flows at any drive: the onset of flow "
                          "is defined where the case fixes the stress ratio (the chute, and planar shear or the "
                          "annulus driven by drive.wall_stress or drive.inner_torque)",
                          to_string(c_.scene));
  return a;
}

}  // namespace ngf
