// The command-line contract of apps/facefit.cc: exit 0 on success, 2 on bad flags or input, one
// clear message, never an abort.

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "support/test_data.h"

namespace facefit {
namespace {

using testing::FacefitBinary;
using testing::RunCommand;

TEST(Cli, HelpListsCommands) {
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " help", &out), 0);
  EXPECT_NE(out.find("info"), std::string::npos) << out;
}

TEST(Cli, NoCommandIsUsageError) {
  EXPECT_EQ(RunCommand(FacefitBinary()), 2);
}

TEST(Cli, UnknownCommandIsExit2) {
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " frobnicate", &out), 2);
  EXPECT_NE(out.find("unknown command 'frobnicate'"), std::string::npos) << out;
}

TEST(Cli, CommandHelpListsOnlyItsFlags) {
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " info --help", &out), 0);
  EXPECT_NE(out.find("--json"), std::string::npos) << out;
  EXPECT_EQ(out.find("--out_mesh"), std::string::npos) << out;
}

TEST(Cli, UnknownFlagIsExit2WithName) {
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " info --no_such_flag=3 x.obj", &out), 2);
  EXPECT_NE(out.find("--no_such_flag"), std::string::npos) << out;
  EXPECT_EQ(out.find("Aborted"), std::string::npos) << out;
}

TEST(Cli, RunsWithHugePagesWhenTheKernelGrantsThemOnRequest) {
  std::ifstream mode("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  std::getline(mode, modes);
  if (modes.find("[madvise]") == std::string::npos) {
    GTEST_SKIP() << "transparent huge pages not in madvise mode here: '" << modes << "'";
  }
  std::string out;
  // The restart keeps the arguments and the exit-code contract.
  EXPECT_EQ(
      RunCommand("env -u GLIBC_TUNABLES " + FacefitBinary() + " info --v=1 /nonexistent.obj", &out),
      2);
  EXPECT_NE(out.find("GLIBC_TUNABLES=glibc.malloc.hugetlb=1"), std::string::npos) << out;
  EXPECT_NE(out.find("/nonexistent.obj"), std::string::npos) << out;
  // A user's own tunables are left alone.
  EXPECT_EQ(RunCommand("env GLIBC_TUNABLES=glibc.malloc.hugetlb=0 " + FacefitBinary() +
                           " info --v=1 /nonexistent.obj",
                       &out),
            2);
  EXPECT_NE(out.find("GLIBC_TUNABLES=glibc.malloc.hugetlb=0"), std::string::npos) << out;
}

TEST(Cli, FlagOfAnotherCommandIsRefused) {
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " info --out_mesh=a.obj x.obj", &out), 2);
  EXPECT_NE(out.find("not a flag of 'facefit info'"), std::string::npos) << out;
}

TEST(Cli, BadFlagValueIsExit2) {
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " info --json=maybe x.obj", &out), 2);
  EXPECT_NE(out.find("--json"), std::string::npos) << out;
}

TEST(Cli, MissingFlagfileIsExit2) {
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " info --flagfile=/nonexistent/p.flags x.obj", &out), 2);
  EXPECT_NE(out.find("--flagfile"), std::string::npos) << out;
}

TEST(Cli, FlagfileWithUnknownFlagIsExit2) {
  const std::string dir = testing::MakeTempDir("cli");
  std::ofstream(dir + "/bad.flags") << "--json\n--definitely_not_a_flag=1\n";
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " info --flagfile=" + dir + "/bad.flags x.obj", &out), 2);
  EXPECT_NE(out.find("definitely_not_a_flag"), std::string::npos) << out;
}

}  // namespace
}  // namespace facefit
