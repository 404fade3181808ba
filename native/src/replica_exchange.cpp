#include "replica_exchange.h"

#include <cmath>

namespace tempera {

double exchange_log_ratio(double I_a, double I_b, double eps_a, double eps_b) {
    // An independent level (eps = infinity) has the same density everywhere: its factor
    // of the ratio is 1. A swap with it is an independence proposal from the uniform
    // density for the other level: a tempered restart.
    bool inf_a = std::isinf(eps_a), inf_b = std::isinf(eps_b);
    if (inf_a && inf_b) return 0.0;
    if (inf_b) return std::log(I_b + eps_a) - std::log(I_a + eps_a);
    if (inf_a) return std::log(I_a + eps_b) - std::log(I_b + eps_b);
    // log f_a(x_b) + log f_b(x_a) - log f_a(x_a) - log f_b(x_b); log(0) = -inf is allowed
    // and only the -inf - -inf case becomes NaN.
    double swapped = std::log(I_b + eps_a) + std::log(I_a + eps_b);
    double current = std::log(I_a + eps_a) + std::log(I_b + eps_b);
    return swapped - current;
}

}  // namespace tempera
