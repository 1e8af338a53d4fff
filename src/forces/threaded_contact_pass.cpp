#include "granheat/forces/threaded_contact_pass.hpp"

namespace granheat {

ContactPassTotals ThreadedContactPass::run(Particles& p, const LeesEdwardsCell& cell, ContactTable& table,
                                           const ContactModel& model, Real dt, const ThreadedPassRequest& request) {
  return run_chunks(
      p, table, request,
      [&](int /*t*/, std::size_t begin, std::size_t end, const PassSinks& out, detail::SinkObserver& sink) {
        if (sink.active())
          return detail::contact_range_for(p, cell, table, model, dt, begin, end, out, request.conduction,
                                           request.prefetch_rows, sink);
        NoObserver none;
        return detail::contact_range_for(p, cell, table, model, dt, begin, end, out, request.conduction,
                                         request.prefetch_rows, none);
      });
}

}  // namespace granheat
