#pragma once
// Summary figures over a run's samples. Over no samples they are undefined: NaN, which the
// metrics JSON holds as null.
#include <vector>

namespace pd::sim {

double mean(const std::vector<double>& v);
double percentile(std::vector<double> v, double p);   // p in [0, 1], linear between samples
double median(std::vector<double> v);

}  // namespace pd::sim
