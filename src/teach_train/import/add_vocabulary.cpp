#include "teach_train/import/add_vocabulary.h"

#include "teach/data/vocabulary.h"
#include "teach/formats/model_file.h"
#include "teach/text/vocabulary.h"

namespace teach::train {

void add_vocabulary(const std::filesystem::path& model_in, const std::filesystem::path& out, const data::Dataset& ds,
                    text::TextEncoder& enc) {
  auto file = formats::read_model_file(model_in);
  formats::check_text_encoder(file.meta, enc.id(), model_in.string());
  std::vector<formats::TensorData> tensors;
  for (const auto& [name, t] : file.tensors.tensors())
    if (name != formats::kVocabularyTensor)  // replaced by the new one
      tensors.push_back({name, t.dtype, t.shape, std::string_view(static_cast<const char*>(t.data), t.nbytes)});
  file.meta.vocabulary = text::embed_vocabulary(data::training_vocabulary(ds), enc);
  formats::write_model_file(out, file.meta, tensors);
}

}  // namespace teach::train
