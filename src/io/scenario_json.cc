#include "quadtune/io/scenario_json.hpp"

#include <tuple>
#include <utility>

#include "quadtune/runtime/flight_mode.hpp"

namespace quadtune {

namespace {

// "frequency_radps": [min, max] of a drawn frequency, each in (0, 1000] rad/s, min <= max.
std::pair<double, double> read_frequency_range(JsonReader& r) {
  const auto w = r.numbers("frequency_radps", 2, Range::positive(1000.0));
  if (w[0] > w[1]) r.fail("frequency_radps", "must be [min, max] with min <= max");
  return {w[0], w[1]};
}

BoundedChannelDisturbanceSpec read_bounded_channel(JsonReader& r) {
  BoundedChannelDisturbanceSpec d;
  const auto bound = r.numbers("bound", 4, Range::non_negative(1000.0));
  d.bound = Eigen::Vector4d(bound[0], bound[1], bound[2], bound[3]);
  std::tie(d.frequency_min_radps, d.frequency_max_radps) = read_frequency_range(r);
  return d;
}

WindSpec read_wind(JsonReader& r) {
  WindSpec w;
  const auto mean = r.numbers("mean_mps", 3, Range::closed(-100.0, 100.0));
  w.mean_W_mps = Eigen::Vector3d(mean[0], mean[1], mean[2]);
  w.gust_amplitude_mps = r.number("gust_amplitude_mps", Range::non_negative(100.0));
  std::tie(w.frequency_min_radps, w.frequency_max_radps) = read_frequency_range(r);
  return w;
}

DisturbanceSpec read_disturbance(JsonReader& r) {
  DisturbanceSpec d;
  switch (r.choice("type", {"bounded_channel", "wind"})) {
    case 1:
      d = read_wind(r);
      break;
    default:
      d = read_bounded_channel(r);
      break;
  }
  r.finish();
  return d;
}

}  // namespace

ScenarioSpec read_scenario_spec(JsonReader& r) {
  ScenarioSpec s;
  s.name = r.string("name");
  if (s.name.empty()) r.fail("name", "must not be empty");
  // integer() reads a long: an unsigned JSON value beyond its range must not wrap around first.
  if (r.has("seed") && r.raw("seed").is_number_unsigned() && r.raw("seed").get<std::uint64_t>() > 1ULL << 53)
    r.fail("seed", "value " + r.raw("seed").dump() + " is out of range: must be an integer in [0, " +
                       std::to_string(kMaxScenarioSeed) + "]");
  s.seed = static_cast<std::uint64_t>(r.integer("seed", 0, kMaxScenarioSeed));
  s.mass_error = r.number("mass_error", Range::closed(0.0, 0.9));
  s.inertia_error = r.number("inertia_error", Range::closed(0.0, 0.9));
  for (JsonReader d : r.objects("disturbances")) s.disturbances.push_back(read_disturbance(d));
  r.finish();
  return s;
}

namespace {

template <typename Vector>
nlohmann::json array_of(const Vector& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

nlohmann::json disturbance_json(const BoundedChannelDisturbance& d) {
  nlohmann::json channels = nlohmann::json::array();
  for (const auto& name : inner_channel_names()) channels.push_back(name);
  return {{"type", "bounded_channel"}, {"channels", channels},
          {"bound", array_of(d.bound)},  {"offset", array_of(d.offset)},
          {"frequency_radps", array_of(d.frequency_radps)}, {"phase_rad", array_of(d.phase_rad)}};
}

nlohmann::json disturbance_json(const Wind& w) {
  return {{"type", "wind"}, {"mean_mps", array_of(w.mean_W_mps)}, {"gust_amplitude_mps", w.gust_amplitude_mps},
          {"frequency_radps", array_of(w.frequency_radps)}, {"phase_rad", array_of(w.phase_rad)}};
}

}  // namespace

nlohmann::json scenario_to_json(const Scenario& s) {
  nlohmann::json j = {{"name", s.name()},
                      {"seed", s.seed()},
                      {"mass_error", s.mass_error()},
                      {"inertia_error", s.inertia_error()},
                      {"mass_scale", s.mass_scale()},
                      {"inertia_scale", array_of(s.inertia_scale())}};
  if (s.is_sample()) j["monte_carlo"] = {{"base_seed", s.sample_base_seed()}, {"index", s.sample_index()}};
  nlohmann::json disturbances = nlohmann::json::array();
  for (const Disturbance& d : s.disturbances())
    disturbances.push_back(std::visit([](const auto& x) { return disturbance_json(x); }, d));
  j["disturbances"] = disturbances;
  return j;
}

}  // namespace quadtune
