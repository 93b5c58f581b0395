// Resolving the group names the style operations use.
#include "core/error.h"
#include "style/phases.h"

namespace tressel::style {

GroupPlan resolve_groups(const scalp::Scalp& scalp, const StyleParams& params) {
  const auto& groups = scalp.groups;
  const size_t G = groups.size();
  GroupPlan plan;
  for (size_t g = 0; g < G; ++g) plan.index[groups[g].name] = g;
  // scene::validate_style_names reports unknown names to the user, at their
  // place in the scene file, before the style runs: here one is a programmer's error.
  auto lookup = [&](const std::string& what, const std::string& name) -> long {
    auto it = plan.index.find(name);
    std::string list;
    for (const auto& gr : groups) list += (list.empty() ? "" : ", ") + gr.name;
    TRESSEL_CHECK(it != plan.index.end(), "style: " << what << " names group '" << name
                                                    << "', which does not exist (groups: "
                                                    << list << ")");
    return long(it->second);
  };
  for (const auto& [name, gs] : params.groups) lookup("/style/groups", name);
  plan.style.assign(G, params.base);
  for (size_t g = 0; g < G; ++g) {
    auto it = params.groups.find(groups[g].name);
    if (it != params.groups.end()) plan.style[g] = it->second;
  }
  plan.sideburn_of.assign(G, -1);
  plan.curl_of.assign(G, -1);
  for (size_t k = 0; k < params.sideburns.size(); ++k)
    for (const auto& n : params.sideburns[k].groups)
      if (long g = lookup("/style/sideburns/" + std::to_string(k), n); g >= 0)
        plan.sideburn_of[g] = int(k);
  for (size_t k = 0; k < params.tip_curls.size(); ++k)
    for (const auto& n : params.tip_curls[k].groups)
      if (long g = lookup("/style/tip_curls/" + std::to_string(k), n); g >= 0)
        plan.curl_of[g] = int(k);
  for (size_t k = 0; k < params.whorls.size(); ++k)
    for (const auto& n : params.whorls[k].groups) lookup("/style/whorls/" + std::to_string(k), n);
  plan.in_cut.assign(params.cuts.size(), std::vector<uint8_t>(G, 0));
  for (size_t k = 0; k < params.cuts.size(); ++k)
    for (const auto& n : params.cuts[k].groups)
      if (long g = lookup("/style/cuts/" + std::to_string(k), n); g >= 0) plan.in_cut[k][g] = 1;
  for (size_t k = 0; k < params.partings.size(); ++k) {
    lookup("/style/partings/" + std::to_string(k) + "/left", params.partings[k].left);
    lookup("/style/partings/" + std::to_string(k) + "/right", params.partings[k].right);
  }
  for (size_t k = 0; k < params.lifts.size(); ++k) {
    lookup("/style/lifts/" + std::to_string(k) + "/left", params.lifts[k].left);
    lookup("/style/lifts/" + std::to_string(k) + "/right", params.lifts[k].right);
  }
  return plan;
}

}  // namespace tressel::style
