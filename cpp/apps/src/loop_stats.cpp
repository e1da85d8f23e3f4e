#include "psvf/bus/loop_stats.hpp"

#include <fstream>
#include <iomanip>

namespace psvf::bus {

namespace {
void write_stat(std::ostream& os, const char* name, const SampleStats& s, bool comma) {
  os << "  \"" << name << "\": {\"count\": " << s.size();
  if (s.size() > 0) {
    os << std::setprecision(6) << ", \"p50\": " << s.percentile(50) << ", \"p99\": " << s.percentile(99)
       << ", \"p999\": " << s.percentile(99.9) << ", \"max\": " << s.max() << ", \"mean\": " << s.mean();
  }
  os << "}" << (comma ? ",\n" : "\n");
}
}  // namespace

void LoopStats::write_json(const std::string& path, const Counters& counters, double nominal_period_us) const {
  if (path.empty()) return;
  std::ofstream os(path);
  os << "{\n  \"nominal_period_us\": " << nominal_period_us << ",\n";
  write_stat(os, "period_us", period_us, true);
  write_stat(os, "jitter_us", jitter_us, true);
  write_stat(os, "latency_us", latency_us, true);
  write_stat(os, "twist_latency_us", twist_latency_us, true);
  os << "  \"counters\": {";
  bool first = true;
  for (const auto& [k, v] : counters.all()) {
    os << (first ? "" : ", ") << "\"" << k << "\": " << v;
    first = false;
  }
  os << "}\n}\n";
}

}  // namespace psvf::bus
