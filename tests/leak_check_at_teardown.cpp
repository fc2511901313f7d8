// Under LeakSanitizer, the leak check runs once, when the last test has finished and before the
// process exits. At exit PoCL's worker threads and TBB's are being torn down while static
// destructors run, and LSan's stop-the-world tracer, which reads every thread's registers and TLS,
// then crashes now and again ("Tracer caught signal 11", a fatal LSan error, not a report: CI saw
// it after ShRecords.BandZeroIsTheDirectionFreeEstimate had passed). After RUN_ALL_TESTS' last
// test the threads idle on their condition variables, so the check runs there; whatever is still
// held is reachable from the globals that hold it, so nothing is found that exit would not find.
// LSan skips its own exit-time check once __lsan_do_leak_check has run.
#include <gtest/gtest.h>

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(leak_sanitizer)
#define VRC_TESTS_HAVE_LSAN 1
#endif
#endif
#if !defined(VRC_TESTS_HAVE_LSAN) && defined(__SANITIZE_ADDRESS__)
#define VRC_TESTS_HAVE_LSAN 1
#endif

#ifdef VRC_TESTS_HAVE_LSAN
#include <sanitizer/lsan_interface.h>

namespace {

class LeakCheckAtTeardown : public testing::Environment {
 public:
  void TearDown() override { __lsan_do_leak_check(); }
};

const testing::Environment* const leak_check = testing::AddGlobalTestEnvironment(new LeakCheckAtTeardown);

}  // namespace
#endif
