// teach._teach: the native half of the Python module `teach` (python/teach/__init__.py holds the
// Pythonic half: argument checking, the Motion class, docstrings). Everything here goes through
// the public C++ API (teach/api/teach.hpp); no LibTorch.
//
// Arrays cross as float64 numpy arrays in C order (copies: a Motion owns its arrays). Generation
// and text encoding release the GIL; a Model is immutable after load, so several Python threads
// may share one.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cstring>

#include "teach/teach.hpp"

namespace py = pybind11;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

Array array_of(const std::vector<double>& v, std::vector<py::ssize_t> shape) {
  Array a(shape);
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(double));
  return a;
}

std::vector<double> vector_of(const Array& a, std::vector<py::ssize_t> shape, const char* name) {
  bool ok = a.ndim() == py::ssize_t(shape.size());
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = a.shape(i) == shape[i];
  if (!ok) {
    std::string want;
    for (auto d : shape) want += (want.empty() ? "" : ", ") + std::to_string(d);
    throw teach::Error(std::string("Motion.") + name + " must have shape (" + want + ")");
  }
  return std::vector<double>(a.data(), a.data() + a.size());
}

// A motion as the dict python/teach/__init__.py turns into a teach.Motion.
py::dict dict_of(const teach::Motion& m) {
  const auto T = py::ssize_t(m.frames);
  py::dict d;
  d["rotations"] = array_of(m.rots, {T, 22, 3, 3});
  d["translation"] = array_of(m.transl, {T, 3});
  d["joints"] = array_of(m.joints, {T, 22, 3});
  d["fps"] = m.fps;
  d["texts"] = m.texts;
  d["lengths"] = m.lengths;
  return d;
}

teach::Motion motion_of(const Array& rotations, const Array& translation, const Array& joints, double fps,
                        std::vector<std::string> texts, std::vector<int64_t> lengths) {
  teach::Motion m;
  m.frames = rotations.ndim() > 0 ? rotations.shape(0) : 0;
  const auto T = py::ssize_t(m.frames);
  m.rots = vector_of(rotations, {T, 22, 3, 3}, "rotations");
  m.transl = vector_of(translation, {T, 3}, "translation");
  m.joints = vector_of(joints, {T, 22, 3}, "joints");
  m.fps = fps;
  m.texts = std::move(texts);
  m.lengths = std::move(lengths);
  return m;
}

teach::GenerateOptions options_of(uint64_t seed, int64_t slerp, const std::string& align, bool mean, int threads,
                                  bool ground) {
  teach::GenerateOptions opt;
  opt.seed = seed;
  opt.slerp_window = slerp;
  opt.align = teach::align_named(align);
  opt.mean = mean;
  opt.ground = ground;
  opt.threads = threads;
  return opt;
}

py::array_t<float> embeddings(const std::vector<float>& e, size_t n, int64_t dim) {
  py::array_t<float> a({py::ssize_t(n), py::ssize_t(dim)});
  if (!e.empty()) std::memcpy(a.mutable_data(), e.data(), e.size() * sizeof(float));
  return a;
}

}  // namespace

PYBIND11_MODULE(_teach, m) {
  m.doc() = "Native half of the teach module (use `import teach`).";
  // teach::Error (every one-line error of the library) -> teach.TeachError, a ValueError.
  py::register_exception<teach::Error>(m, "TeachError", PyExc_ValueError);

  m.def("version", [] { return std::string(teach::version()); });
  m.def("shipped_model_path",
        [](const std::string& method) { return teach::shipped_model_path(teach::method_named(method)); });
  m.def("names", [](const std::string& what) {
    if (what == "method") return teach::method_names();
    if (what == "align") return teach::align_names();
    return teach::format_names();
  });
  m.def("seconds_to_frames",
        [](double s, const std::string& where, double fps) { return teach::seconds_to_frames(s, where, fps); });

  // The skeleton the motions are posed on.
  m.attr("JOINT_NAMES") = teach::joint_names();
  m.attr("PARENTS") = teach::joint_parents();
  m.attr("REST_OFFSETS") = array_of(teach::joint_rest_offsets(), {teach::kNumJoints, 3});
  m.attr("Y_UP_TO_Z_UP") = array_of(teach::yup_to_zup(), {3, 3});

  py::class_<teach::Model>(m, "Model")
      .def_static("load",
                  [](const std::filesystem::path& path, const std::filesystem::path& text_encoder_dir) {
                    teach::LoadOptions opt;
                    opt.text_encoder_dir = text_encoder_dir;
                    py::gil_scoped_release nogil;
                    return teach::Model::load(path, opt);
                  })
      .def_property_readonly("method", [](const teach::Model& self) { return teach::name_of(self.method()); })
      .def_property_readonly("fps", &teach::Model::fps)
      .def_property_readonly("past_frames", &teach::Model::past_frames)
      .def_property_readonly("default_slerp_window", &teach::Model::default_slerp_window)
      .def_property_readonly("max_action_frames", &teach::Model::max_action_frames)
      .def_property_readonly("max_total_frames", &teach::Model::max_total_frames)
      .def_property_readonly("path", &teach::Model::path)
      .def_property_readonly("vocabulary",
                             [](const teach::Model& self) {
                               std::vector<std::string> texts;
                               for (const auto& e : self.vocabulary()) texts.push_back(e.text);
                               return texts;
                             })
      .def_property_readonly("sentence_dim", &teach::Model::sentence_dim)
      .def("generate",
           [](const teach::Model& self, const std::vector<std::string>& texts, const std::vector<int64_t>& frames,
              uint64_t seed, int64_t slerp, const std::string& align, bool mean, int threads, bool ground) {
             if (texts.size() != frames.size()) throw teach::Error("generate: one duration per text");
             std::vector<teach::Action> actions(texts.size());
             for (size_t i = 0; i < texts.size(); ++i) actions[i] = {texts[i], frames[i]};
             const auto opt = options_of(seed, slerp, align, mean, threads, ground);
             teach::Motion out;
             {
               py::gil_scoped_release nogil;
               out = self.generate(actions, opt);  // validates the actions first
             }
             return dict_of(out);
           })
      .def("session",
           [](const teach::Model& self, uint64_t seed, int64_t slerp, const std::string& align, bool mean, int threads,
              bool ground, int64_t max_actions, int64_t max_frames) {
             teach::SessionLimits limits;
             limits.max_actions = max_actions, limits.max_frames = max_frames;
             return self.session(options_of(seed, slerp, align, mean, threads, ground), limits);
           })
      .def("encode_text",
           [](const teach::Model& self, const std::vector<std::string>& texts, int threads) {
             std::vector<float> e;
             {
               py::gil_scoped_release nogil;
               e = self.encode_text(texts, threads);
             }
             return embeddings(e, texts.size(), self.sentence_dim());
           })
      // The reports as the JSON text of teach explain --json (one serializer for both).
      .def("explain", [](const teach::Model& self, const std::vector<std::string>& prompts, int threads) {
        std::string j = "[";
        {
          py::gil_scoped_release nogil;
          for (const auto& r : self.explain(prompts, threads)) j += (j.size() > 1 ? ", " : "") + teach::json_of(r);
        }
        return j + "]";
      });

  // A session is used by one thread at a time (the Python class holds a lock); appends release
  // the GIL so other threads' sessions on the same Model run meanwhile.
  py::class_<teach::Session>(m, "Session")
      .def("append",
           [](teach::Session& self, const std::string& text, int64_t frames) {
             teach::Motion out;
             {
               py::gil_scoped_release nogil;
               out = self.append({text, frames});
             }
             return dict_of(out);
           })
      .def("finish",
           [](teach::Session& self) {
             teach::Motion out;
             {
               py::gil_scoped_release nogil;
               out = self.finish();
             }
             return dict_of(out);
           })
      .def("motion", [](const teach::Session& self) { return dict_of(self.motion()); })
      .def("reset", &teach::Session::reset)
      .def_property_readonly("actions", &teach::Session::actions)
      .def_property_readonly("frames", &teach::Session::frames)
      .def_property_readonly("pending_frames", &teach::Session::pending_frames)
      .def_property_readonly("held_back", &teach::Session::held_back)
      .def_property_readonly("finished", &teach::Session::finished);

  py::class_<teach::SentenceEncoder>(m, "SentenceEncoder")
      .def_static("load",
                  [](const std::filesystem::path& dir) {
                    py::gil_scoped_release nogil;
                    return teach::SentenceEncoder::load(dir);
                  })
      .def_property_readonly("dim", &teach::SentenceEncoder::dim)
      .def("encode", [](const teach::SentenceEncoder& self, const std::vector<std::string>& texts, int threads) {
        std::vector<float> e;
        {
          py::gil_scoped_release nogil;
          e = self.encode(texts, threads);
        }
        return embeddings(e, texts.size(), self.dim());
      });

  m.def("similarity", [](py::array_t<float, py::array::c_style | py::array::forcecast> a,
                         py::array_t<float, py::array::c_style | py::array::forcecast> b) {
    if (a.ndim() != 1 || b.ndim() != 1 || a.size() != b.size() || a.size() == 0)
      throw teach::Error("similarity: expected two embeddings of the same non-zero length");
    return teach::similarity(a.data(), b.data(), a.size());
  });

  m.def("save_motion", [](const std::filesystem::path& path, const std::string& format, const Array& rotations,
                          const Array& translation, const Array& joints, double fps, std::vector<std::string> texts,
                          std::vector<int64_t> lengths, double bvh_scale) {
    auto motion = motion_of(rotations, translation, joints, fps, std::move(texts), std::move(lengths));
    teach::ExportOptions opt;
    opt.bvh_scale = bvh_scale;
    py::gil_scoped_release nogil;
    if (format.empty())
      teach::save(motion, path, opt);
    else
      teach::save(motion, path, format, opt);
  });
  m.def("load_motion", [](const std::filesystem::path& path) {
    teach::Motion motion;
    {
      py::gil_scoped_release nogil;
      motion = teach::load_motion(path);
    }
    return dict_of(motion);
  });
}
