// The stored episodes of a results database: its `episodes(config, trial,
// method, format, data)` table, one row per recorded trial and method, format
// "json-zlib-1" (experiments/episode/episode.hpp: the JSON of episode_text,
// zlib-compressed). The recorder stores episodes during a run; `record`
// stores them afterwards; the report and `replay` read them.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/params.hpp"

namespace foresight::experiments {

/// A stored episode's key.
struct EpisodeKey {
  int config = 0, trial = 0, method = 0;
};

/// Writes (or replaces) one episode in the results database `db` (creating
/// the episodes table if it is missing). Throws InputError.
void store_episode(const std::string& db, const EpisodeKey& key, const std::string& episode_text);

/// Every stored episode key of `db`, ordered; empty when there is no episodes table.
std::vector<EpisodeKey> list_episodes(const std::string& db);

/// One stored episode, decompressed, or nullopt. Throws InputError on a corrupt row.
std::optional<json> load_episode(const std::string& db, const EpisodeKey& key);

}  // namespace foresight::experiments
