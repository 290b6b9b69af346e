// The run keywords (config/keywords.h): when frames are drawn and what a failure does: the
// interval, the schedule, the writer's queue and the error policy.
#include "keywords.h"

#include <string>

namespace osao {

namespace {

// `every`
void read_every(Cursor& c, Settings& s) {
  s.every = c.integer("the interval in steps", 1, 1000000000000LL);
}

// `schedule`
void read_schedule(Cursor& c, Settings& s) {
  s.caller_schedule = c.choice({"every", "caller"}) == "caller";
}

// `queue`
void read_queue(Cursor& c, Settings& s) {
  s.queue = int(c.integer("the number of frames written behind the simulation", 0, 64));
}

// `renderers`
void read_renderers(Cursor& c, Settings& s) {
  const std::string how = c.choice({"per_node", "per_gpu", "every_rank"});
  s.renderers = how == "per_node"  ? Renderers::per_node
                : how == "per_gpu" ? Renderers::per_gpu
                                   : Renderers::every_rank;
}

// `on_error`
void read_on_error(Cursor& c, Settings& s) {
  s.on_error = c.choice({"warn", "abort"}) == "warn" ? ErrorPolicy::warn : ErrorPolicy::abort;
}

// `max_failures`
void read_max_failures(Cursor& c, Settings& s) {
  s.max_failures = int(c.integer("the number of consecutive failed frames", 1, 1000000));
}

}  // namespace

const KeywordTable& run_keywords() {
  static const KeywordTable h = {
      {"every", read_every},
      {"schedule", read_schedule},
      {"queue", read_queue},
      {"on_error", read_on_error},
      {"max_failures", read_max_failures},
      {"renderers", read_renderers},
  };
  return h;
}

}  // namespace osao
