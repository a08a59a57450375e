#pragma once
// The files a closed-loop flight leaves: its metrics as JSON and its per-tick trace as CSV
// (docs/formats.md §12, §10.4).
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "quadtune/io/csv.hpp"
#include "quadtune/sim/flight_record.hpp"

namespace quadtune {

nlohmann::ordered_json metrics_to_json(const FlightMetrics& metrics);

// The trace as text (numbers as %.10g).
std::string flight_trace_csv(const FlightRecord& record, ControllerType type);
// The same rows streamed to `path` (whole or not at all, io/csv.hpp CsvWriter): memory the 64 KiB
// buffer only; with NumberFormat::ten_digits the bytes of flight_trace_csv.
void write_flight_trace_csv(const std::string& path, const FlightRecord& record, ControllerType type,
                            NumberFormat format = NumberFormat::ten_digits);

// The same trace written tick by tick while the flight goes on (quadtune simulate): hand it every
// tick (write), then commit(); until then `path` is untouched, and a stream destroyed uncommitted
// leaves nothing behind. The bytes of write_flight_trace_csv of the same flight. A second thread
// turns the rows into text while the flight goes on (blocks of 128 rows, at most four waiting:
// memory about 0.2 MB whatever the flight's length); a failure to write reaches the flight at its
// next block or at commit().
class FlightTraceStream {
 public:
  FlightTraceStream(const std::string& path, FlightMode mode, ControllerType type,
                    NumberFormat format = NumberFormat::ten_digits);
  ~FlightTraceStream();
  FlightTraceStream(const FlightTraceStream&) = delete;
  FlightTraceStream& operator=(const FlightTraceStream&) = delete;

  void write(const Tick<double>& tick);
  void commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quadtune
