// A closed interval of values, as config keys give them ({min, max}).
#ifndef HRC_BASE_RANGE_H_
#define HRC_BASE_RANGE_H_

namespace hrc {

// A closed interval from which a value is drawn uniformly.
struct Range {
  double min = 0;
  double max = 0;
  bool operator==(const Range&) const = default;
};

template <typename V>
void Fields(V& v, Range& s) {
  v(s.min, s.max);
}

}  // namespace hrc

#endif  // HRC_BASE_RANGE_H_
