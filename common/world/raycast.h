#pragma once
// A brute-force ray caster over the same scene the Renderer rasterises: one ray per pixel
// against every box and every room's floor and ceiling. Slow and simple; the reference that the
// rasteriser is checked and benchmarked against.
#include "world/renderer.h"

namespace mnemo::world {

/// Axial depth (mm, 0 invalid) and instance ids, as Renderer::Render, without colour.
void RaycastDepth(const Home& home, const World& world, const CameraModel& camera, const InstanceIds& ids,
                  const Eigen::Isometry3d& world_T_camera, std::vector<uint16_t>* depth_mm,
                  std::vector<uint16_t>* instance);

}  // namespace mnemo::world
