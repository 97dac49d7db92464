#pragma once
// Order statistics of a sample, written once for the methods (the median method's estimate) and
// the reports (summary.json's medians and quartiles).
//
// quantile(v, q) interpolates linearly between the order statistics x_(1) <= … <= x_(n) at
// h = q·(n − 1) (Hyndman and Fan's type 7, R's and NumPy's default): x_(⌊h⌋) + (h − ⌊h⌋)·(x_(⌊h⌋+1) − x_(⌊h⌋)).
// The median is its q = 1/2: the middle value, or between the two middle values of an even sample.
#include <vector>

namespace regbench {

// NaN when `values` is empty; q in [0, 1].
double quantile(std::vector<double> values, double q);
double median(std::vector<double> values);

}  // namespace regbench
