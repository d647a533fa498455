#include "experiments/spec/plugin_loader.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include <openssl/evp.h>

#include "core/error.hpp"
#include "core/input.hpp"
#include "experiments/spec/plugin.hpp"

namespace foresight::experiments {

namespace fs = std::filesystem;

const char* plugin_abi() { return FORESIGHT_PLUGIN_ABI; }

std::string file_sha256(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw InputError(path, "cannot read the plugin library");
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  bool ok = ctx && EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) == 1;
  try {
    (void)check_regular_file(fd, path);
  } catch (...) {
    ::close(fd);
    throw;
  }
  char buf[1 << 16];
  for (ssize_t n; ok && (n = ::read(fd, buf, sizeof buf)) != 0;) {
    if (n < 0) ok = false;
    else ok = EVP_DigestUpdate(ctx.get(), buf, static_cast<size_t>(n)) == 1;
  }
  ::close(fd);
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (!ok || EVP_DigestFinal_ex(ctx.get(), md, &len) != 1) throw InputError(path, "cannot read the plugin library");
  std::string hex;
  for (unsigned int i = 0; i < len; ++i) {
    char b[3];
    std::snprintf(b, sizeof b, "%02x", md[i]);
    hex += b;
  }
  return hex;
}

void load_plugin_library(const std::string& path, Plugins& plugins, const std::string& where) {
  std::error_code ec;
  if (path.empty()) throw InputError(where, "an empty plugin library path");
  const fs::path abs = fs::weakly_canonical(fs::absolute(path, ec), ec);
  const std::string name = abs.empty() ? path : abs.string();
  for (const auto& l : plugins.loaded)
    if (l.path == name) return;
  if (!fs::exists(name, ec)) throw InputError(where, "no such plugin library: " + path);
  const std::string sha = file_sha256(name);  // also: a regular file
  void* lib = ::dlopen(name.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!lib) {
    const char* e = ::dlerror();
    throw InputError(name, std::string("cannot load the plugin library: ") + (e ? e : "unknown error"));
  }
  using AbiFn = const char* (*)();
  using RegisterFn = void (*)(Plugins&);
  auto abi = reinterpret_cast<AbiFn>(::dlsym(lib, "foresight_plugin_abi_v1"));
  auto reg = reinterpret_cast<RegisterFn>(::dlsym(lib, "foresight_plugin_register_v1"));
  if (!abi || !reg) {
    ::dlclose(lib);
    throw InputError(name, "not a foresight plugin library (no foresight_plugin_abi_v1 and "
                           "foresight_plugin_register_v1; define them with FORESIGHT_PLUGIN of "
                           "experiments/spec/plugin.hpp)");
  }
  const std::string theirs = abi();
  if (theirs != plugin_abi()) {
    ::dlclose(lib);
    throw InputError(name, "built for another foresight (" + excerpt(theirs, 120) + "; this program is " +
                               plugin_abi() + "): rebuild the plugin against this foresight");
  }
  try {
    reg(plugins);
  } catch (const InputError&) {
    throw;
  } catch (const std::logic_error& e) {  // Registry::add: a name registered twice
    throw InputError(name, std::string("cannot register its plugins: ") + e.what());
  }
  plugins.loaded.push_back({name, sha, theirs});  // never dlclose'd: the registries hold its factories
}

std::vector<std::string> plugin_paths(const nlohmann::json& doc, const std::string& file) {
  std::vector<std::string> out;
  if (!doc.is_object() || !doc.contains("plugins")) return out;
  const auto& list = doc["plugins"];
  if (!list.is_array()) throw InputError(at_pointer(file, "/plugins"), "expected an array of plugin library paths", "/plugins");
  const fs::path dir = fs::path(file).parent_path();
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string ptr = "/plugins/" + std::to_string(i);
    if (!list[i].is_string() || list[i].get<std::string>().empty())
      throw InputError(at_pointer(file, ptr), "expected the path of a plugin library (.so)", ptr);
    const fs::path p = list[i].get<std::string>();
    out.push_back((p.is_absolute() ? p : dir / p).string());
  }
  return out;
}

}  // namespace foresight::experiments
