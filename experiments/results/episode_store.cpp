#include "experiments/results/episode_store.hpp"

#include <stdexcept>

#include "core/error.hpp"
#include "experiments/episode/episode.hpp"
#include "core/input.hpp"
#include "experiments/results/sqlite.hpp"

namespace foresight::experiments {

void store_episode(const std::string& path, const EpisodeKey& key, const std::string& episode) {
  sqlite::Database db(path, sqlite::Database::Mode::read_write,
                      "cannot open the results database for writing", false);
  db.exec(sqlite::episodes_table_sql(), path, "cannot create the episodes table");
  sqlite::Statement st = db.prepare("INSERT OR REPLACE INTO episodes VALUES (?, ?, ?, ?, ?)");
  const std::string blob = deflate_text(episode);
  st.bind(1, key.config);
  st.bind(2, key.trial);
  st.bind(3, key.method);
  st.bind_static_text(4, kEpisodeFormat);
  st.bind_blob(5, blob.data(), blob.size());
  try {
    st.run("cannot store the episode");
  } catch (const std::runtime_error& e) {
    throw InputError(path, e.what());
  }
}

std::vector<EpisodeKey> list_episodes(const std::string& path) {
  sqlite::Database db(path, sqlite::Database::Mode::read_only, "cannot open the results database", false);
  std::vector<EpisodeKey> keys;
  auto st = db.try_prepare("SELECT config, trial, method FROM episodes ORDER BY config, trial, method");
  if (!st) return keys;  // a database without recorded episodes
  while (st->row()) keys.push_back({st->integer(0), st->integer(1), st->integer(2)});
  return keys;
}

std::optional<json> load_episode(const std::string& path, const EpisodeKey& key) {
  sqlite::Database db(path, sqlite::Database::Mode::read_only, "cannot open the results database", false);
  auto st = db.try_prepare("SELECT format, data FROM episodes WHERE config = ? AND trial = ? AND method = ?");
  if (!st) return std::nullopt;
  st->bind(1, key.config);
  st->bind(2, key.trial);
  st->bind(3, key.method);
  if (!st->row()) return std::nullopt;
  const std::string format = st->text(0);
  const std::string where = path + ": episode (config " + std::to_string(key.config) + ", trial " +
                            std::to_string(key.trial) + ", method " + std::to_string(key.method) + ")";
  if (format != kEpisodeFormat) throw InputError(where, "unknown episode format '" + format + "'");
  std::string text;
  try {
    text = inflate_text(st->blob(1));
  } catch (const std::exception& e) {
    throw InputError(where, e.what());
  }
  json j;
  try {
    j = parse_json_strict(text, "episode");
  } catch (const InputError& e) {
    throw InputError(where, std::string("the episode is not valid JSON: ") + e.what());
  }
  // What every reader of an episode takes for granted (render, report).
  if (!j.is_object()) throw InputError(where, "the episode is not a JSON object");
  for (const char* k : {"width", "height"})
    if (!j.contains(k) || !j[k].is_number_integer() || j[k].get<long long>() < 1 || j[k].get<long long>() > 65536)
      throw InputError(where, std::string("the episode's '") + k + "' is not a grid side in [1, 65536]");
  if (!j.contains("ticks") || !j["ticks"].is_array()) throw InputError(where, "the episode has no list of ticks");
  return j;
}

}  // namespace foresight::experiments
