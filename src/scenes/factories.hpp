// The constructors of the scenes, one per file; Scene::create picks one by the case's scene.
// Internal to scenes/.
#pragma once
#include <memory>

#include "ngf/scenes/scene.hpp"

namespace ngf {
std::unique_ptr<Scene> make_planar_shear(const CaseConfig& c);
std::unique_ptr<Scene> make_annular(const CaseConfig& c);
std::unique_ptr<Scene> make_chute(const CaseConfig& c);
std::unique_ptr<Scene> make_split_bottom(const CaseConfig& c);
}  // namespace ngf
