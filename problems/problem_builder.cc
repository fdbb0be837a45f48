#include "problems/problem_builder.h"

namespace calib {

const NameTable<Derivatives>& DerivativesNames() {
  static const NameTable<Derivatives> names = {{Derivatives::kChainRule, "chain_rule"},
                                               {Derivatives::kChainAutodiff, "chain_autodiff"},
                                               {Derivatives::kNumeric, "numeric"}};
  return names;
}

}  // namespace calib
