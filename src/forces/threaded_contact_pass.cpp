#include "granheat/forces/threaded_contact_pass.hpp"

#include <omp.h>

#include <algorithm>
#include <string>

#include "granheat/core/error.hpp"

namespace granheat {

namespace {

// Observer of the threaded pass: the network and the heat deposit. It never
// needs the stored elastic energy (ContactRecord::elastic_energy stays 0).
struct SinkObserver {
  static constexpr bool skips_elastic_energy = true;
  ThermalNetwork* network;
  Real* deposit;
  void operator()(const ContactRecord& c) const {
    if (network) network->push_back(c.i, c.j, c.conductance, c.branch);
    if (deposit) {
      deposit[c.i] += 0.5 * c.dissipated;
      deposit[c.j] += 0.5 * c.dissipated;
    }
  }
};

template <bool Rolling, bool Twisting, std::size_t Fields>
ContactPassTotals observer_dispatch(const Particles& p, const LeesEdwardsCell& cell, ContactTable& table,
                                    const ContactModel& model, Real dt, std::size_t begin, std::size_t end,
                                    const PassSinks& out, const ConductionInPass& heat, bool prefetch,
                                    SinkObserver& observe) {
  if (observe.network != nullptr || observe.deposit != nullptr)
    return detail::contact_range<Rolling, Twisting, Fields>(p, cell, table, model, dt, begin, end, out, heat, prefetch,
                                                            observe);
  NoObserver none;
  return detail::contact_range<Rolling, Twisting, Fields>(p, cell, table, model, dt, begin, end, out, heat, prefetch,
                                                          none);
}

// The number of fused temperature fields is a compile-time constant of the
// pass (its heat rows have a fixed length).
template <bool Rolling, bool Twisting>
ContactPassTotals range_dispatch(const Particles& p, const LeesEdwardsCell& cell, ContactTable& table,
                                 const ContactModel& model, Real dt, std::size_t begin, std::size_t end,
                                 const PassSinks& out, const ConductionInPass& heat, bool prefetch,
                                 SinkObserver& observe) {
  static_assert(detail::kMaxFusedFields == 3);
  switch (heat.fields) {
    case 0:
      return observer_dispatch<Rolling, Twisting, 0>(p, cell, table, model, dt, begin, end, out, heat, prefetch,
                                                     observe);
    case 1:
      return observer_dispatch<Rolling, Twisting, 1>(p, cell, table, model, dt, begin, end, out, heat, prefetch,
                                                     observe);
    case 2:
      return observer_dispatch<Rolling, Twisting, 2>(p, cell, table, model, dt, begin, end, out, heat, prefetch,
                                                     observe);
    default:
      return observer_dispatch<Rolling, Twisting, 3>(p, cell, table, model, dt, begin, end, out, heat, prefetch,
                                                     observe);
  }
}

ContactPassTotals run_range(const Particles& p, const LeesEdwardsCell& cell, ContactTable& table,
                            const ContactModel& model, Real dt, std::size_t begin, std::size_t end,
                            const PassSinks& out, const ConductionInPass& heat, bool prefetch, SinkObserver& observe) {
  if (model.use_rolling && model.use_twisting)
    return range_dispatch<true, true>(p, cell, table, model, dt, begin, end, out, heat, prefetch, observe);
  if (model.use_rolling)
    return range_dispatch<true, false>(p, cell, table, model, dt, begin, end, out, heat, prefetch, observe);
  if (model.use_twisting)
    return range_dispatch<false, true>(p, cell, table, model, dt, begin, end, out, heat, prefetch, observe);
  return range_dispatch<false, false>(p, cell, table, model, dt, begin, end, out, heat, prefetch, observe);
}

}  // namespace

ContactPassTotals ThreadedContactPass::run(Particles& p, const LeesEdwardsCell& cell, ContactTable& table,
                                           const ContactModel& model, Real dt, const ThreadedPassRequest& request) {
  const std::size_t n = p.size(), pairs = table.size();
  const int threads = std::max(1, request.threads);
  const ConductionInPass& heat = request.conduction;
  const bool conduct = heat.fields > 0;
  if (heat.fields > detail::kMaxFusedFields)
    throw Error("fused conduction of " + std::to_string(heat.fields) + " temperature fields (at most " +
                std::to_string(detail::kMaxFusedFields) + ")");
  const std::size_t stride = heat_sums_stride(heat.fields);
  if (request.network) request.network->clear();
  if (scratch_.size() != static_cast<std::size_t>(threads)) scratch_.resize(static_cast<std::size_t>(threads));

  auto chunk = [&](int t) -> std::pair<std::size_t, std::size_t> {
    const auto T = static_cast<std::size_t>(threads), k = static_cast<std::size_t>(t);
    return {pairs * k / T, pairs * (k + 1) / T};
  };
  auto run_thread = [&](int t) {
    Scratch& s = scratch_[static_cast<std::size_t>(t)];
    PassSinks out;
    SinkObserver observe{nullptr, nullptr};
    if (t == 0) {  // (the others do not touch these arrays before the barrier)
      if (!request.forces_zeroed) {
        std::fill(p.force.begin(), p.force.end(), Vec3::Zero());
        std::fill(p.torque.begin(), p.torque.end(), Vec3::Zero());
      }
      if (conduct) request.heat_sums->assign(stride * n, 0.0);
      out = {p.force.data(), p.torque.data(), conduct ? request.heat_sums->data() : nullptr};
      observe = {request.network, request.heat_deposit ? request.heat_deposit->data() : nullptr};
    } else {
      // The pairs are sorted by i < j: this chunk touches no grain below its
      // first pair's i, so only [low, n) is added below (and zeroed again
      // there, so that the sums start from zero at the next pass without a
      // pass of their own).
      const auto [begin, end] = chunk(t);
      s.low = begin < end ? static_cast<std::size_t>(table.first[begin]) : n;
      if (!s.clean) {  // first use, or a pass that did not finish
        s.force.clear();
        s.torque.clear();
        s.heat_sums.clear();
        s.deposit.clear();
      }
      s.clean = false;
      if (s.force.size() != n) {
        s.force.assign(n, Vec3::Zero());
        s.torque.assign(n, Vec3::Zero());
      }
      if (conduct && s.heat_sums.size() != stride * n) s.heat_sums.assign(stride * n, 0.0);
      if (request.heat_deposit && s.deposit.size() != n) s.deposit.assign(n, 0.0);
      s.network.clear();
      out = {s.force.data(), s.torque.data(), conduct ? s.heat_sums.data() : nullptr};
      observe = {request.network ? &s.network : nullptr, request.heat_deposit ? s.deposit.data() : nullptr};
    }
    const auto [begin, end] = chunk(t);
    s.totals = run_range(p, cell, table, model, dt, begin, end, out, heat, request.prefetch_rows, observe);
  };

  if (threads == 1) {
    run_thread(0);
    return scratch_[0].totals;
  }
#pragma omp parallel num_threads(threads)
  {
    // Every chunk runs even if OpenMP gave fewer threads than asked for.
    const int team = omp_get_num_threads();
    for (int t = omp_get_thread_num(); t < threads; t += team) run_thread(t);
#pragma omp barrier
    // Add the other threads' sums in thread order, grain by grain.
    std::size_t low = n;
    for (std::size_t k = 1; k < static_cast<std::size_t>(threads); ++k) low = std::min(low, scratch_[k].low);
#pragma omp for schedule(static)
    for (std::size_t i = low; i < n; ++i) {
      for (std::size_t k = 1; k < static_cast<std::size_t>(threads); ++k) {
        Scratch& s = scratch_[k];
        if (i < s.low) continue;  // untouched by chunk k
        p.force[i] += s.force[i];
        p.torque[i] += s.torque[i];
        s.force[i].setZero();
        s.torque[i].setZero();
        if (conduct) {
          for (std::size_t c = stride * i; c < stride * (i + 1); ++c) {
            (*request.heat_sums)[c] += s.heat_sums[c];
            s.heat_sums[c] = 0.0;
          }
        }
        if (request.heat_deposit) {
          (*request.heat_deposit)[i] += s.deposit[i];
          s.deposit[i] = 0.0;
        }
      }
    }
  }
  ContactPassTotals totals = scratch_[0].totals;
  for (std::size_t k = 1; k < static_cast<std::size_t>(threads); ++k) {
    scratch_[k].clean = true;  // zero again up to the grains below low, which the chunk did not touch
    totals += scratch_[k].totals;
    if (request.network) request.network->append(scratch_[k].network);
  }
  return totals;
}

}  // namespace granheat
