// The registry's loadable modules: methods listed from placeholders without loading their module,
// the module loaded on the first create(), its registrations filling in the placeholders.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "regbench/core/error.hpp"
#include "regbench/core/locations.hpp"
#include "regbench/core/registry.hpp"

namespace regbench {
namespace {

// A method that does nothing: only its identity matters here.
class Dummy : public Method {
 public:
  std::string name() const override { return "dummy"; }
  Result solve(const Problem&, const Budget&, Rng&) override { return {}; }
};

MethodInfo dummy_info(const std::string& description) {
  return {"dummy", description, "none", [](const nlohmann::json&) { return std::make_unique<Dummy>(); }};
}

TEST(RegistryModules, PlaceholderIsListedAndFilledInByItsModule) {
  MethodRegistry r;
  ASSERT_TRUE(r.add_placeholder(dummy_info("a dummy"), "regbench_no_such_module"));
  ASSERT_NE(r.find("dummy"), nullptr);
  EXPECT_EQ(r.find("dummy")->description, "a dummy");
  EXPECT_FALSE(r.find("dummy")->make);  // placeholders carry no factory
  try {
    r.create("dummy");
    FAIL() << "created a method whose module does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("regbench_no_such_module not found"), std::string::npos) << e.what();
  }
  // The module's own registration (a different description: the listing is stale).
  EXPECT_TRUE(r.add(dummy_info("a dummy, reworded")));
  EXPECT_NE(r.create("dummy"), nullptr);
  EXPECT_EQ(r.stale_listings(), std::vector<std::string>{"dummy"});
  EXPECT_FALSE(r.add(dummy_info("again")));  // a second registration is refused
  EXPECT_FALSE(r.add_placeholder(dummy_info("again"), "m"));
}

bool pagmo_loaded() {
  void* h = dlopen("libpagmo.so.8", RTLD_NOW | RTLD_NOLOAD);
  if (h) dlclose(h);
  return h != nullptr;
}

// One test, since a module once loaded stays loaded for the process.
TEST(RegistryModules, PagmoMethodsAreListedWithoutLoadingPagmoAndMadeByTheModule) {
  auto& r = MethodRegistry::instance();
  const char* names[] = {"pagmo-sga", "pagmo-de", "pagmo-cmaes", "pagmo-pso"};
  for (const char* n : names) {
    const MethodInfo* m = r.find(n);
    ASSERT_NE(m, nullptr) << n;
    EXPECT_FALSE(m->description.empty());
    EXPECT_NE(m->options_help.find("population (0)"), std::string::npos) << n;
  }
  EXPECT_FALSE(pagmo_loaded()) << "listing the pagmo methods loaded libpagmo";
  // Option errors come from the module's own reader, as before.
  EXPECT_THROW(r.create("pagmo-de", {{"F", 2.0}}), InputError);
  EXPECT_TRUE(pagmo_loaded());
  for (const char* n : names) EXPECT_EQ(r.create(n)->name(), n);
  EXPECT_TRUE(r.stale_listings().empty());
}

TEST(RegistryModules, DataDirectoryHoldsThePresets) {
  const std::string data = data_directory();
  ASSERT_FALSE(data.empty());
  EXPECT_TRUE(std::filesystem::is_regular_file(data + "/presets/crossing.json")) << data;
  EXPECT_FALSE(module_directories().empty());
}

}  // namespace
}  // namespace regbench
