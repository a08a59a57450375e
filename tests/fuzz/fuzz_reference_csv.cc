// libFuzzer: reference-path CSV files (io/reference_json.hpp, the "csv" path of a problem's
// reference; docs/formats.md). The loader takes a path; each input accepted as the cubic spline is
// read as the quintic too, which needs 3 rows and may refuse it, but only with an InputError. An accepted path
// is sampled at its knots, between them and beyond the last: every sample finite (no NaN passed on).
#include "fuzz_support.hpp"
#include "quadtune/io/reference_json.hpp"

namespace {
template <typename Spline>
void sample_at(const Spline& path, double t) {
  const quadtune::PathSample s = path.at(t);
  FUZZ_REQUIRE(s.p_W_m.allFinite() && s.v_W_mps.allFinite() && s.a_W_mps2.allFinite());
}

template <typename Spline>
void sample(const Spline& path) {
  const std::vector<double>& t = path.time_s();
  FUZZ_REQUIRE(t.size() >= 2);
  for (std::size_t k = 0; k < t.size() && k < 64; ++k) {
    sample_at(path, t[k]);
    if (k + 1 < t.size()) sample_at(path, 0.5 * (t[k] + t[k + 1]));
  }
  sample_at(path, t.back() + 1.0);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtune;
  const std::string path = fuzz::write_input(data, size, "path.csv");
  // The quintic spline needs 3 rows where the cubic needs 2: it may refuse what the cubic takes, but
  // only with an InputError.
  if (fuzz::accepts([&] { sample(load_path_csv(path)); })) fuzz::accepts([&] { sample(load_path_csv_quintic(path)); });
  return 0;
}
