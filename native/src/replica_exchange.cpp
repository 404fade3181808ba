#include "replica_exchange.h"

#include <cmath>

namespace tempera {

double exchange_log_ratio(double I_a, double I_b, double eps_a, double eps_b) {
    // log f_a(x_b) + log f_b(x_a) - log f_a(x_a) - log f_b(x_b); log(0) = -inf is allowed
    // and only the -inf - -inf case becomes NaN.
    double swapped = std::log(I_b + eps_a) + std::log(I_a + eps_b);
    double current = std::log(I_a + eps_a) + std::log(I_b + eps_b);
    return swapped - current;
}

}  // namespace tempera
