// The MuJoCo engine's factory in a build without MuJoCo (GRASP_HAVE_MUJOCO off).
#include "mujoco_engine.hpp"

namespace grasp::sim {

Result<std::unique_ptr<PhysicsEngine>> make_mujoco_engine(const WorldConfig& /*cfg*/, const SimArm& /*arm*/,
                                                          SceneState& /*s*/) {
  return make_error(ErrorCode::kUnsupported,
                    "physics: mujoco: this build has no MuJoCo (install libmujoco-dev and reconfigure)");
}

}  // namespace grasp::sim
