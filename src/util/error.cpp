#include "util/error.hpp"

#include <sstream>

namespace interpslam {

void requireOptionRange(bool ok, const std::string& option, const std::string& range, double value) {
  if (ok) return;
  std::ostringstream os;
  os << option << ": must be " << range << ", got " << value;
  throw Error(os.str());
}

}  // namespace interpslam
