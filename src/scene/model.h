// The modeling pipeline of a scene: head -> scalp -> style -> strands.
#pragma once

#include <optional>

#include "accel/accel.h"
#include "core/cancel.h"
#include "hair/texel.h"
#include "scene/scene.h"

namespace tressel::scene {

/// Everything modeled from a scene, with the time each stage took (seconds).
struct Model {
  TriMesh head;
  /// What /head/fit found (the head's transform, its cranium sphere), when the scene has one.
  std::optional<head::HeadFit> head_fit;
  scalp::Scalp scalp;
  style::Styled styled;
  hair::Strands strands;
  double head_seconds = 0, scalp_seconds = 0, style_seconds = 0, hair_seconds = 0;
  /// Every phase in order: head, scalp, the style's phases ("style: ..."), hair.
  std::vector<style::PhaseTime> phases;
  double total_seconds() const {
    return head_seconds + scalp_seconds + style_seconds + hair_seconds;
  }
};

/// How far to model: the scalp alone (for `tressel scalp`), or everything.
enum class Stage { scalp, hair };

/// Loads or builds the head, projects the scalp, styles it and samples the hair.
/// With `cancel` given, checks it between the stages and throws Cancelled once it is set.
Model build_model(const Scene& scene, accel::Device& device, Stage stage = Stage::hair,
                  const CancelFlag* cancel = nullptr);

/// The scene's render.texel settings that make the texels (hair::make_texel_set,
/// hair::straight_texels).
hair::TexelParams texel_params(const Scene& scene);

/// Resolves a path from the scene file against the scene's directory.
std::string resolve_path(const Scene& scene, const std::string& path);

}  // namespace tressel::scene
