#include "teach/formats/model_vocabulary.h"

#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "teach/core/error.h"

namespace teach::formats {

std::string vocabulary_json(const std::vector<VocabularyEntry>& entries) {
  auto j = nlohmann::json::array();
  for (const auto& e : entries) {
    nlohmann::json o = {{"text", e.text}, {"pairs", e.pairs}, {"seconds", e.seconds}};
    if (!e.paraphrase_of.empty()) o["paraphrase_of"] = e.paraphrase_of;
    j.push_back(std::move(o));
  }
  return j.dump();
}

std::vector<VocabularyEntry> parse_vocabulary(const std::string& json, const std::string& where) {
  const std::string what = where + ": vocabulary";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json);
  } catch (const nlohmann::json::exception&) {
    throw Error(what + " is not valid JSON");
  }
  if (!j.is_array()) throw Error(what + " must be an array of {\"text\", \"pairs\", \"seconds\"}");
  std::vector<VocabularyEntry> out;
  for (const auto& e : j) {
    if (!e.is_object() || !e.contains("text") || !e["text"].is_string() || !e.contains("pairs") ||
        !e["pairs"].is_number_integer() || !e.contains("seconds") || !e["seconds"].is_number())
      throw Error(what + " must be an array of {\"text\", \"pairs\", \"seconds\"}");
    std::string of;
    if (e.contains("paraphrase_of")) {
      if (!e["paraphrase_of"].is_string() || e["paraphrase_of"].get<std::string>().empty())
        throw Error(what + ": paraphrase_of must be a non-empty text");
      of = e["paraphrase_of"].get<std::string>();
    }
    out.push_back({e["text"].get<std::string>(), e["pairs"].get<int64_t>(), e["seconds"].get<double>(), of});
  }
  return out;
}

void read_vocabulary_embeddings(const SafeTensors& st, Vocabulary& v, const std::string& where) {
  if (v.empty()) {
    if (st.contains(kVocabularyTensor))
      throw Error(where + ": tensor " + std::string(kVocabularyTensor) + " without a vocabulary in the metadata");
    return;
  }
  if (!st.contains(kVocabularyTensor))
    throw Error(where + ": a vocabulary in the metadata but no tensor " + std::string(kVocabularyTensor));
  const auto& t = st.tensors().at(kVocabularyTensor);
  if (t.shape.size() != 2 || t.shape[1] <= 0)
    throw Error(where + ": " + std::string(kVocabularyTensor) + " must be [texts, dim]");
  const float* data = st.f32(kVocabularyTensor, {int64_t(v.entries.size()), t.shape[1]});
  v.dim = t.shape[1];
  v.embeddings.assign(data, data + v.entries.size() * size_t(v.dim));
  check_vocabulary(v, where);
}

void check_vocabulary(const Vocabulary& v, const std::string& where) {
  if (v.empty()) return;
  if (v.dim <= 0 || v.embeddings.size() != v.entries.size() * size_t(v.dim))
    throw Error(where + ": the vocabulary has " + std::to_string(v.entries.size()) + " texts but " +
                std::to_string(v.embeddings.size()) + " embedding values of width " + std::to_string(v.dim));
  std::set<std::string> seen;
  for (const auto& e : v.entries) {
    if (e.text.empty() || !seen.insert(e.text).second)
      throw Error(where + ": vocabulary texts must be non-empty and unique ('" + printable(e.text) + "')");
    if (e.pairs < 0 || !std::isfinite(e.seconds) || e.seconds < 0)
      throw Error(where + ": vocabulary text '" + printable(e.text) + "' has negative or non-finite counts");
  }
  for (size_t i = 0; i < v.entries.size(); ++i) {
    double norm = 0;
    for (int64_t k = 0; k < v.dim; ++k) {
      const float x = v.embeddings[i * size_t(v.dim) + size_t(k)];
      if (!std::isfinite(x)) throw Error(where + ": vocabulary embeddings must be finite");
      norm += double(x) * x;
    }
    // A zero row has no cosine similarity to anything.
    if (norm == 0)
      throw Error(where + ": the embedding of vocabulary text '" + printable(v.entries[i].text) + "' is 0");
  }
}

}  // namespace teach::formats
