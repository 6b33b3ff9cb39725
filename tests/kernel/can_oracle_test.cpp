// can-utils as the oracle, in the QEMU guest on vcan0: candump and `pd-diag can dump` record
// the same cangen traffic (standard, extended, remote, CAN FD), and must agree line for line
// (the kernel's own stamps, the same frames); a burst of 100,000 frames must come out with stamps that never go back, and every
// frame the kernel dropped for pd-diag's socket must be counted and shown as candump -d shows
// it; cansend and `pd-diag can send` must send the same frame for everything cansend sends as
// written, and pd-diag must refuse what cansend refuses or silently changes.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "firmware_iface/candump.h"

namespace pd {
namespace {

// Runs a shell script; its exit status (the step that failed, by the script's numbering).
int run(const std::string& script) {
  const int rc = std::system(script.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128 + (WIFSIGNALED(rc) ? WTERMSIG(rc) : 0);
}

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// The frames of a candump -L log, without the markers that told the script both recorders
// were up (extended id 1FFFFFFE: cangen's random standard ids can be any 11-bit id, 7FE too,
// and a frame of them filtered out as a marker was once a flake); DROPCOUNT lines counted apart.
constexpr uint32_t kMarkerId = 0x1FFFFFFE;

struct Recording {
  std::vector<fw::CandumpLine> frames;
  std::vector<std::string> dropcounts;
  std::vector<std::string> unparsed;
};

Recording read_log(const std::string& path) {
  Recording r;
  for (const auto& l : lines_of(path)) {
    if (l.empty()) continue;
    if (fw::candump_comment(l)) {
      r.dropcounts.push_back(l);
      continue;
    }
    auto p = fw::parse_candump(l);
    if (!p) {
      r.unparsed.push_back(l + " (" + p.error() + ")");
      continue;
    }
    if (!p->fd && p->frame.extended && p->frame.id == kMarkerId) continue;
    r.frames.push_back(*p);
  }
  return r;
}

// Waits until both recorders have written the marker: both sockets are bound.
const char* kBothUp =
    "i=0; until grep -q ' 1FFFFFFE#' /tmp/o_a.log 2>/dev/null && grep -q ' 1FFFFFFE#' /tmp/o_b.log 2>/dev/null; do "
    "  i=$((i+1)); [ $i -le 150 ] || exit 10; /tools/cansend vcan0 1FFFFFFE#01 || exit 10; sleep 0.1; "
    "done; ";

TEST(CanUtilsOracle, CandumpAndPdDiagRecordTheSameCangenTrafficLineForLine) {
  ASSERT_EQ(::access("/tools/candump", X_OK), 0) << "can-utils not in the guest";
  ASSERT_EQ(::access("/tools/pd-diag", X_OK), 0);
  const std::string script = std::string(
      "rm -f /tmp/o_a.log /tmp/o_b.log; "
      "/tools/candump -L vcan0 > /tmp/o_a.log & c=$!; "
      "/tools/pd-diag can dump --bus socketcan:vcan0 > /tmp/o_b.log & d=$!; ") + kBothUp +
      // Standard frames with random ids, lengths and data; extended; remote requests; a 2 ms
      // gap so that neither reader falls behind on the emulated CPU.
      "/tools/cangen vcan0 -n 600 -g 2 || exit 11; "
      "/tools/cangen vcan0 -n 300 -g 2 -e || exit 12; "
      "/tools/cangen vcan0 -n 200 -g 2 -R || exit 13; "
      "/tools/cangen vcan0 -n 100 -g 2 -e -R || exit 14; "
      // CAN FD (vcan's MTU is CANFD_MTU): plain, with bit-rate switch, extended.
      "/tools/cangen vcan0 -n 100 -g 2 -f || exit 18; "
      "/tools/cangen vcan0 -n 100 -g 2 -b -e || exit 19; "
      "/tools/cansend vcan0 7FF#02 || exit 15; "
      "i=0; until grep -q ' 7FF#02' /tmp/o_a.log && grep -q ' 7FF#02' /tmp/o_b.log; do "
      "  i=$((i+1)); [ $i -le 100 ] || exit 16; sleep 0.1; done; "
      "kill -INT $c $d; wait $c; wait $d || exit 17";
  ASSERT_EQ(run(script), 0) << "the recording script failed at that step";
  const Recording a = read_log("/tmp/o_a.log"), b = read_log("/tmp/o_b.log");
  EXPECT_TRUE(a.unparsed.empty()) << "candump wrote a line pd-diag cannot read: " << a.unparsed.front();
  EXPECT_TRUE(b.unparsed.empty()) << b.unparsed.front();
  EXPECT_TRUE(a.dropcounts.empty() && b.dropcounts.empty()) << "a reader fell behind; the comparison needs all";
  ASSERT_EQ(a.frames.size(), 1401u);
  EXPECT_EQ(std::count_if(b.frames.begin(), b.frames.end(), [](const fw::CandumpLine& l) { return l.fd.has_value(); }), 200)
      << "pd-diag shows CAN FD frames as candump does";
  ASSERT_EQ(b.frames.size(), a.frames.size());
  size_t differ = 0;
  for (size_t i = 0; i < a.frames.size(); ++i)
    if (!(a.frames[i] == b.frames[i]) && differ++ < 5)
      ADD_FAILURE() << "line " << i << ": candump " << fw::format_candump(a.frames[i]) << ", pd-diag "
                    << fw::format_candump(b.frames[i]);
  EXPECT_EQ(differ, 0u);
  for (size_t i = 1; i < b.frames.size(); ++i)
    ASSERT_GE(b.frames[i].timestamp_us, b.frames[i - 1].timestamp_us) << "pd-diag's stamp went back at line " << i;
  // candump's log through `pd-diag can decode`: its CAN FD lines are read and said to be no puck
  // traffic (they were "data byte '#4' is not hexadecimal"); random classic frames may or may
  // not decode as puck traffic, and those that do not are named.
  ASSERT_EQ(run("/tools/pd-diag can decode < /tmp/o_a.log > /tmp/o_dec.txt 2> /tmp/o_dec.err; true"), 0);
  const auto decoded = lines_of("/tmp/o_dec.txt");
  const auto fd_said = std::count_if(decoded.begin(), decoded.end(), [](const std::string& l) {
    return l.find("CAN FD frame") != std::string::npos && l.find("not puck traffic") != std::string::npos;
  });
  EXPECT_EQ(fd_said, 200);
  for (const auto& l : lines_of("/tmp/o_dec.err")) EXPECT_EQ(l.find("not hexadecimal"), std::string::npos) << l;
}

// What a recorder made of the bursts: frames of ids 123 and 124 (cangen -D i: a counter in the
// data), stamps that went back, the drops it reported.
struct BurstAccount {
  uint64_t printed = 0, printed_123 = 0, backwards = 0, out_of_order = 0, dropped = 0, total = 0, lines = 0;
  std::vector<std::string> not_candumps_words;
};

BurstAccount account(const Recording& r) {
  static const std::regex drop_line(R"(DROPCOUNT: dropped (\d+) CAN frames? on 'vcan0' socket \(total drops (\d+)\))");
  BurstAccount a;
  std::optional<uint64_t> last[2];
  for (size_t i = 0; i < r.frames.size(); ++i) {
    const auto& f = r.frames[i];
    if (i > 0) a.backwards += f.timestamp_us < r.frames[i - 1].timestamp_us;
    if (f.fd || f.frame.extended || f.frame.len != 8 || (f.frame.id != 0x123 && f.frame.id != 0x124)) continue;
    uint64_t v = 0;
    for (int k = 0; k < 8; ++k) v |= uint64_t{f.frame.data[k]} << (8 * k);
    auto& l = last[f.frame.id - 0x123];
    if (l && v <= *l) ++a.out_of_order;
    l = v;
    ++a.printed;
    a.printed_123 += f.frame.id == 0x123;
  }
  for (const auto& line : r.dropcounts) {
    ++a.lines;
    std::smatch m;
    if (!std::regex_match(line, m, drop_line)) {
      a.not_candumps_words.push_back(line);
      continue;
    }
    a.dropped += std::stoull(m[1]);
    a.total = std::stoull(m[2]);
  }
  return a;
}

// Each recorder's log (candump's in /tmp/o_a.log, pd-diag's in /tmp/o_b.log), read, accounted
// and held to what every recording must be: all lines parse, no stamp back, counters in order,
// DROPCOUNT lines in candump's words that add up; then `check` for the test's own figures.
void for_each_recorder(const std::function<void(const char* who, const BurstAccount&)>& check) {
  for (const char* who : {"candump", "pd-diag"}) {
    SCOPED_TRACE(who);
    const Recording r = read_log(who == std::string("candump") ? "/tmp/o_a.log" : "/tmp/o_b.log");
    EXPECT_TRUE(r.unparsed.empty()) << r.unparsed.front();
    const BurstAccount a = account(r);
    EXPECT_EQ(a.backwards, 0u) << "stamps that went back";
    EXPECT_EQ(a.out_of_order, 0u);
    EXPECT_TRUE(a.not_candumps_words.empty()) << "not candump -d's words: " << a.not_candumps_words.front();
    EXPECT_EQ(a.dropped, a.total) << "the lines' counts add up to the last total";
    check(who, a);
  }
}

// 100,000 frames as fast as cangen sends them, into receive queues big enough for all of them
// (candump -r, pd-diag --rcvbuf: the guest runs as root, so past rmem_max): every frame is
// recorded by both, in order, and no stamp goes back.
TEST(CanUtilsOracle, ABurstOf100000FramesIsRecordedWholeWithStampsThatNeverGoBack) {
  ASSERT_EQ(::access("/tools/cangen", X_OK), 0);
  const std::string script = std::string(
      "rm -f /tmp/o_a.log /tmp/o_b.log; "
      "/tools/candump -d -r 268435456 -L vcan0 > /tmp/o_a.log & c=$!; "
      "/tools/pd-diag can dump --rcvbuf 268435456 --bus socketcan:vcan0 > /tmp/o_b.log 2> /tmp/o_b.err & d=$!; ") +
      kBothUp +
      "/tools/cangen vcan0 -n 100000 -g 0 -p 100 -I 123 -L 8 -D i || exit 11; "
      "i=0; until grep -q ' 7FF#03' /tmp/o_a.log && grep -q ' 7FF#03' /tmp/o_b.log; do "
      "  i=$((i+1)); [ $i -le 1200 ] || exit 13; [ $((i % 10)) -ne 1 ] || /tools/cansend vcan0 7FF#03; sleep 0.1; done; "
      "kill -INT $c $d; wait $c; wait $d || exit 14";
  ASSERT_EQ(run(script), 0) << "the burst script failed at that step";
  for_each_recorder([](const char* who, const BurstAccount& a) {
    EXPECT_EQ(a.printed_123, 100000u) << a.total << " dropped";
    EXPECT_EQ(a.lines, 0u) << "drops despite a queue for all of them";
    std::printf("%s: %llu of 100000 frames recorded, %llu stamps back\n", who,
                static_cast<unsigned long long>(a.printed_123), static_cast<unsigned long long>(a.backwards));
  });
  for (const auto& l : lines_of("/tmp/o_b.err")) EXPECT_EQ(l.find("granted"), std::string::npos) << l;
}

// 5,000 frames while both recorders are stopped (SIGSTOP), on the kernel's default queue: the
// kernel must drop for each. What a recorder printed plus what it says the kernel dropped is
// exactly what was sent, and candump is held to the same account, so the two count alike.
TEST(CanUtilsOracle, FramesTheKernelDropsAreCountedAndShownAsCandumpShowsThem) {
  const std::string script = std::string(
      "rm -f /tmp/o_a.log /tmp/o_b.log; "
      "/tools/candump -d -L vcan0 > /tmp/o_a.log & c=$!; "
      "/tools/pd-diag can dump --bus socketcan:vcan0 > /tmp/o_b.log & d=$!; ") + kBothUp +
      "kill -STOP $c $d; /tools/cangen vcan0 -n 5000 -g 0 -p 100 -I 124 -L 8 -D i || exit 12; kill -CONT $c $d; "
      // Both drain their queues; then the kernel hands each socket its drop count with the
      // next frame it queues.
      "sleep 3; i=0; until grep -q ' 7FF#03' /tmp/o_a.log && grep -q ' 7FF#03' /tmp/o_b.log; do "
      "  i=$((i+1)); [ $i -le 600 ] || exit 13; /tools/cansend vcan0 7FF#03; sleep 0.1; done; "
      "kill -INT $c $d; wait $c; wait $d || exit 14";
  ASSERT_EQ(run(script), 0) << "the script failed at that step";
  for_each_recorder([](const char* who, const BurstAccount& a) {
    EXPECT_GT(a.lines, 0u) << "the kernel must have dropped frames while the recorder was stopped";
    EXPECT_EQ(a.printed + a.total, 5000u) << a.printed << " frames printed, " << a.total << " dropped";
    std::printf("%s: %llu of 5000 frames printed, %llu dropped and reported\n", who,
                static_cast<unsigned long long>(a.printed), static_cast<unsigned long long>(a.total));
  });
  // candump -d's DROPCOUNT lines pass through `pd-diag can decode` as they are.
  ASSERT_EQ(run("grep DROPCOUNT /tmp/o_a.log > /tmp/o_drops.txt; "
                "/tools/pd-diag can decode < /tmp/o_a.log 2>/dev/null | grep DROPCOUNT > /tmp/o_drops_dec.txt; true"),
            0);
  EXPECT_FALSE(lines_of("/tmp/o_drops.txt").empty());
  EXPECT_EQ(lines_of("/tmp/o_drops_dec.txt"), lines_of("/tmp/o_drops.txt"));
}

// cansend and pd-diag can send, given the same text: the frames candump records.
TEST(CanUtilsOracle, CansendAndPdDiagCanSendAgreeOnEveryFormCansendSendsAsWritten) {
  struct Case {
    const char* text;
    enum { same, both_refuse, cansend_changes } expect;
  };
  const Case cases[] = {
      {"5A1#11.22.33", Case::same},       {"5a1#112233", Case::same},        {"123#R", Case::same},
      {"123#r", Case::same},              {"123#R4", Case::same},            {"1F334455#1122334455667788", Case::same},
      {"00000123#R2", Case::same},        {"123#", Case::same},              {"7FF#00.11.", Case::same},
      {"213##311", Case::same},           {"213##0112233445566778899", Case::same},
      {"12#00", Case::both_refuse},       {"123#1", Case::both_refuse},      {"123#11..22", Case::both_refuse},
      {"123##", Case::both_refuse},       {"123#zz", Case::both_refuse},
      {"FFF#00", Case::cansend_changes},  {"123#112233445566778899", Case::cansend_changes},
      {"123#R9", Case::cansend_changes},  {"40000123#00", Case::cansend_changes},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const std::string t = c.text;
    // Each tool's frame, recorded by candump; the exit status of each.
    const std::string script =
        "rm -f /tmp/o_s.log; /tools/candump -L vcan0 > /tmp/o_s.log & c=$!; "
        "i=0; until grep -q ' 1FFFFFFE#' /tmp/o_s.log 2>/dev/null; do i=$((i+1)); [ $i -le 150 ] || exit 10; "
        "  /tools/cansend vcan0 1FFFFFFE#01; sleep 0.1; done; "
        "/tools/cansend vcan0 '" + t + "' > /dev/null 2>&1; echo $? > /tmp/o_rc1; /tools/cansend vcan0 1FFFFFFE#02; "
        "/tools/pd-diag can send --bus socketcan:vcan0 '" + t + "' > /dev/null 2> /tmp/o_err; echo $? > /tmp/o_rc2; "
        "/tools/cansend vcan0 1FFFFFFE#03; "
        "i=0; until grep -q ' 1FFFFFFE#03' /tmp/o_s.log; do i=$((i+1)); [ $i -le 100 ] || exit 11; sleep 0.1; done; "
        "kill -INT $c; wait $c";
    ASSERT_EQ(run(script), 0);
    const int rc_cansend = std::stoi(lines_of("/tmp/o_rc1").at(0)), rc_pd = std::stoi(lines_of("/tmp/o_rc2").at(0));
    // What each sent: the frames between the markers 1FFFFFFE#01, #02 and #03.
    std::vector<std::string> by_cansend, by_pd;
    int section = 0;
    for (const auto& l : lines_of("/tmp/o_s.log")) {
      auto p = fw::parse_candump(l);
      ASSERT_TRUE(p) << "candump wrote a line pd-diag cannot read: " << l << ": " << p.error();
      if (!p->fd && p->frame.id == kMarkerId && p->frame.extended && p->frame.len == 1) {
        section = p->frame.data[0];
        continue;
      }
      fw::CandumpLine bare = *p;
      bare.timestamp_us = 0;
      if (section == 1) by_cansend.push_back(fw::format_candump(bare));
      if (section == 2) by_pd.push_back(fw::format_candump(bare));
    }
    const std::string err = lines_of("/tmp/o_err").empty() ? "" : lines_of("/tmp/o_err")[0];
    switch (c.expect) {
      case Case::same:
        EXPECT_EQ(rc_cansend, 0);
        EXPECT_EQ(rc_pd, 0) << err;
        ASSERT_EQ(by_cansend.size(), 1u);
        EXPECT_EQ(by_pd, by_cansend);
        break;
      case Case::both_refuse:
        EXPECT_NE(rc_cansend, 0);
        EXPECT_TRUE(by_cansend.empty());
        EXPECT_EQ(rc_pd, 2) << "pd-diag must refuse it as a usage error";
        EXPECT_TRUE(by_pd.empty());
        break;
      case Case::cansend_changes:
        EXPECT_EQ(rc_cansend, 0) << "cansend takes it";
        ASSERT_EQ(by_cansend.size(), 1u);
        EXPECT_EQ(rc_pd, 2) << "pd-diag must refuse what cansend changes";
        EXPECT_TRUE(by_pd.empty());
        EXPECT_NE(err.find("cansend"), std::string::npos) << "the reason says what cansend would do: " << err;
        break;
    }
  }
}

}  // namespace
}  // namespace pd
