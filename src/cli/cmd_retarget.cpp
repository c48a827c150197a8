// teach retarget: one BVH clip onto the SMPL body, with its quality report; optionally saved in
// any output format by its suffix (clip_amass.npz: AMASS-style, clip.mp4: to watch it, ...).
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "teach/formats/bvh.h"
#include "teach/generate/generator.h"
#include "teach/io/format_registry.h"
#include "teach/prepare/retarget.h"

namespace teach::cli {

void print_retarget_quality(const std::string& label, const prepare::RetargetQuality& q) {
  std::printf(
      "%-40s bone %5.2f deg (max %6.2f)  torso %5.2f deg  root %5.3f m  foot-height %5.3f m  floor shift %+6.3f m  "
      "joints %5.3f m  glitch frames %d\n",
      label.c_str(), q.bone_mean_deg, q.bone_max_deg, q.torso_mean_deg, q.root_error_m, q.foot_height_error_m,
      q.floor_shift_m, q.joint_error_m, q.glitch_frames_repaired);
}

Command register_retarget(CLI::App& app) {
  auto* sub = app.add_subcommand("retarget", "Retarget a BVH clip onto the 22-joint SMPL body and report the error");
  struct Opts {
    std::string bvh, rig, out;
    bool bones = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("BVH", o->bvh, "BVH file")->required();
  sub->add_option("--rig", o->rig, "Rig map JSON (data/rigs/*.json)")->required();
  sub->add_option("--out", o->out,
                  "Write the retargeted clip (30 fps) in the format its suffix names: _amass.npz (AMASS-style, "
                  "axis-angle poses), .npz, .bvh, .glb, .html, .mp4, .gif");
  sub->add_flag("--bones", o->bones, "Print the error of every mapped bone");
  return {sub, [o] {
            auto map = prepare::load_rig_map(o->rig);
            auto bvh = formats::load_bvh(o->bvh);
            auto r = prepare::retarget_bvh(bvh, map);
            print_retarget_quality(o->bvh, r.quality);
            std::printf("frames %lld at %.0f fps, unit %.6g m, up %c, leg scale %.3f\n",
                        static_cast<long long>(r.motion.frames()), r.fps, r.quality.unit_scale, r.quality.up_axis,
                        r.quality.scale);
            if (o->bones)
              for (const auto& b : r.quality.bones)
                std::printf("  %-32s %-11s mean %6.2f  max %6.2f deg\n", b.bone.c_str(),
                            b.articulated ? "articulated" : "torso", b.mean_deg, b.max_deg);
            if (!o->out.empty()) {
              io::save_motion(o->out, generate::to_motion_result(r.motion, {}, r.fps), io::format_spec_of_path(o->out));
              std::printf("wrote %s\n", o->out.c_str());
            }
            return 0;
          }};
}

}  // namespace teach::cli
