// Tests of ResultDirectory (the output directory as one unit): a commit replaces the target in
// one step and leaves no staging directory; an uncommitted one leaves the target as it was; the
// lock refuses a second holder at once (its message names the pid); a target holding files that
// are not an ngf result is refused and left untouched; staging directories of killed runs are
// removed, those of other targets are not; names too long for the file system and a parent that
// cannot be written fail with the path; the working directory is never a target; nested results
// (`check/` with its own lock) are carried over a commit of the enclosing directory.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "ngf/errors.hpp"
#include "ngf/io/result_dir.hpp"

namespace fs = std::filesystem;
using ngf::OutputDirectoryError;
using ngf::ResultDirectory;

namespace {

class ResultDir : public ::testing::Test {
 protected:
  fs::path root, target;
  void SetUp() override {
    root = fs::temp_directory_path() / ("ngf_test_result_dir_" + std::to_string(::getpid()));
    fs::remove_all(root);
    fs::create_directories(root);
    target = root / "res";
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(root, fs::perms::owner_all, fs::perm_options::add, ec);
    if (!HasFailure()) fs::remove_all(root, ec);
    else std::cerr << "[ kept ] test files in " << root << "\n";
  }
  static void write(const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  // The names in `dir` (sorted).
  static std::set<std::string> names(const fs::path& dir) {
    std::set<std::string> out;
    for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
    return out;
  }
  // The staging directories of `target` in root.
  std::set<std::string> stages() const {
    std::set<std::string> out;
    for (const std::string& n : names(root))
      if (n.rfind(".res.ngf-stage-", 0) == 0) out.insert(n);
    return out;
  }
  // An error message of `f` (which must throw E).
  template <class E, class F>
  static std::string message_of(F f) {
    try {
      f();
    } catch (const E& e) {
      return e.what();
    }
    ADD_FAILURE() << "no exception thrown";
    return {};
  }
};

TEST_F(ResultDir, CommitCreatesTheTargetInOneStep) {
  {
    ResultDirectory out(target.string());
    EXPECT_EQ(fs::path(out.staging()).parent_path(), fs::canonical(root)) << "staging beside the target";
    EXPECT_FALSE(fs::exists(target)) << "nothing is visible before the commit";
    write(fs::path(out.staging()) / "summary.json", "new");
    out.commit();
    EXPECT_TRUE(out.committed());
  }
  EXPECT_EQ(read(target / "summary.json"), "new");
  EXPECT_TRUE(stages().empty());
  EXPECT_TRUE(fs::exists(root / ".res.ngf-lock")) << "the lock file stays beside the target";
}

TEST_F(ResultDir, CommitReplacesThePreviousResultAsAWhole) {
  write(target / "old.resolved.toml", "x");
  write(target / "old.h5", "x");
  write(target / "summary.json", "old");
  {
    ResultDirectory out(target.string());
    write(fs::path(out.staging()) / "new.resolved.toml", "y");
    write(fs::path(out.staging()) / "summary.json", "new");
    out.commit();
  }
  EXPECT_EQ(names(target), (std::set<std::string>{"new.resolved.toml", "summary.json"}));
  EXPECT_EQ(read(target / "summary.json"), "new");
  EXPECT_TRUE(stages().empty()) << "the previous result is removed";
}

TEST_F(ResultDir, WithoutCommitTheTargetStaysAsItWas) {
  write(target / "summary.json", "old");
  {
    ResultDirectory out(target.string());
    write(fs::path(out.staging()) / "summary.json", "new");
  }
  EXPECT_EQ(names(target), (std::set<std::string>{"summary.json"}));
  EXPECT_EQ(read(target / "summary.json"), "old");
  EXPECT_TRUE(stages().empty()) << "the uncommitted staging directory is removed";
}

TEST_F(ResultDir, ASecondHolderIsRefusedAtOnceWithThePid) {
  write(target / "summary.json", "old");
  auto first = std::make_unique<ResultDirectory>(target.string());
  const std::string msg = message_of<OutputDirectoryError>([&] { ResultDirectory second(target.string()); });
  EXPECT_NE(msg.find("is in use by another ngf run (pid " + std::to_string(::getpid()) + ")"), std::string::npos) << msg;
  EXPECT_NE(msg.find(target.string()), std::string::npos) << msg;
  EXPECT_EQ(stages().size(), 1u) << "the refused one creates and removes nothing";
  EXPECT_EQ(read(target / "summary.json"), "old");
  first.reset();
  EXPECT_NO_THROW(ResultDirectory again(target.string())) << "the lock is released with its holder";
}

TEST_F(ResultDir, ForeignFilesAreNeverSwappedAway) {
  for (const std::string f : {"notes.txt", "sub/data.csv", "data.h5"}) {
    SCOPED_TRACE(f);
    fs::remove_all(target);
    write(target / "summary.json", "old");
    write(target / f, "mine");
    const std::string msg = message_of<OutputDirectoryError>([&] { ResultDirectory out(target.string()); });
    EXPECT_NE(msg.find("holds files that are not an ngf result (e.g. '" + f + "')"), std::string::npos) << msg;
    EXPECT_EQ(read(target / f), "mine");
    EXPECT_TRUE(stages().empty());
    EXPECT_FALSE(fs::exists(root / ".res.ngf-lock")) << "nothing is created beside a refused directory";
  }
}

TEST_F(ResultDir, NgfOutputsAndNestedResultsAreAccepted) {
  write(target / "a.resolved.toml", "");
  write(target / "a.h5", "");
  write(target / "a.xdmf", "");
  write(target / "summary.json.partial", "");
  write(target / "member_1/member_1.resolved.toml", "");
  write(target / "member_1/error.json", "");
  write(target / "check/check.json", "");
  write(target / ".check.ngf-lock", "");
  write(target / "series.csv", "");
  EXPECT_NO_THROW(ResultDirectory out(target.string()));
  write(target / "run.h5", "");                 // the case's own result, without its resolved case
  write(target / "member_2/member_2.h5", "");  // a member named after its directory
  EXPECT_NO_THROW(ResultDirectory out(target.string(), "run"));
  EXPECT_THROW(ResultDirectory out(target.string(), "other"), OutputDirectoryError) << "run.h5 is not case other's";
}

TEST_F(ResultDir, StaleStagingOfThisTargetIsRemovedOnly) {
  const fs::path stale = root / ".res.ngf-stage-12345-0123456789abcdef";
  const fs::path stale_old = root / ".res.ngf-stage-12345-0123456789abcdef-old";
  const fs::path other = root / ".res2.ngf-stage-12345-0123456789abcdef";
  const fs::path lookalike = root / ".res.ngf-stage-mine";
  for (const auto& p : {stale, stale_old, other, lookalike}) write(p / "summary.json", "");
  ResultDirectory out(target.string());
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_FALSE(fs::exists(stale_old));
  EXPECT_TRUE(fs::exists(other)) << "another target's staging";
  EXPECT_TRUE(fs::exists(lookalike)) << "not a staging name";
}

TEST_F(ResultDir, NamesTooLongFailBeforeAnythingIsWritten) {
  ResultDirectory out(target.string());
  const std::string name(300, 'n');
  const std::string msg = message_of<ngf::InputError>([&] { out.check_names({"summary.json", name + ".h5"}, "case.name"); });
  EXPECT_NE(msg.find("case.name"), std::string::npos) << msg;
  EXPECT_NE(msg.find("too long"), std::string::npos) << msg;
  EXPECT_TRUE(fs::is_empty(out.staging())) << "the check leaves nothing behind";
  EXPECT_NO_THROW(out.check_names({"m/", "m/m.h5", "summary.json"}, "case.name"));
  EXPECT_TRUE(fs::is_empty(out.staging()));
}

TEST_F(ResultDir, AnUnwritableParentNamesThePathAndTheReason) {
  write(root / "file", "");
  const std::string msg = message_of<OutputDirectoryError>([&] { ResultDirectory out((root / "file" / "res").string()); });
  EXPECT_NE(msg.find((root / "file").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("Not a directory"), std::string::npos) << msg;
  if (::geteuid() != 0) {  // permissions do not bind root
    fs::create_directories(root / "ro");
    fs::permissions(root / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    const std::string m2 = message_of<OutputDirectoryError>([&] { ResultDirectory out((root / "ro" / "res").string()); });
    EXPECT_NE(m2.find("Permission denied"), std::string::npos) << m2;
    fs::permissions(root / "ro", fs::perms::owner_all);
  }
}

TEST_F(ResultDir, ATargetThatIsAFileOrTheWorkingDirectoryIsRefused) {
  write(target, "a file");
  const std::string msg = message_of<OutputDirectoryError>([&] { ResultDirectory out(target.string()); });
  EXPECT_NE(msg.find("is not a directory"), std::string::npos) << msg;
  EXPECT_EQ(read(target), "a file");
  fs::remove(target);
  fs::create_directories(target / "sub");
  const fs::path cwd = fs::current_path();
  fs::current_path(target / "sub");
  const std::string m1 = message_of<OutputDirectoryError>([&] { ResultDirectory out("."); });
  const std::string m2 = message_of<OutputDirectoryError>([&] { ResultDirectory out(".."); });
  fs::current_path(cwd);
  EXPECT_NE(m1.find("working directory"), std::string::npos) << m1;
  EXPECT_NE(m2.find("working directory"), std::string::npos) << m2;
  EXPECT_TRUE(fs::is_directory(target / "sub"));
}

TEST_F(ResultDir, DiscardStagedKeepsWhatIsNamed) {
  ResultDirectory out(target.string());
  write(fs::path(out.staging()) / "a.resolved.toml", "");
  write(fs::path(out.staging()) / "a.h5", "");
  write(fs::path(out.staging()) / "m/summary.json", "");
  out.discard_staged({"a.resolved.toml"});
  EXPECT_EQ(names(out.staging()), (std::set<std::string>{"a.resolved.toml"}));
}

TEST_F(ResultDir, ANestedResultIsCarriedOverACommit) {
  {
    ResultDirectory check((target / "check").string());
    write(fs::path(check.staging()) / "check.json", "report");
    check.commit();
  }
  ASSERT_TRUE(fs::exists(target / ".check.ngf-lock"));
  {
    ResultDirectory out(target.string());
    write(fs::path(out.staging()) / "summary.json", "run");
    out.commit();
  }
  EXPECT_EQ(read(target / "summary.json"), "run");
  EXPECT_EQ(read(target / "check" / "check.json"), "report") << "the run's commit keeps the check";
}

TEST(RunId, SixteenHexDigitsAndFresh) {
  const std::string a = ngf::new_run_id(), b = ngf::new_run_id();
  EXPECT_TRUE(std::regex_match(a, std::regex("[0-9a-f]{16}"))) << a;
  EXPECT_NE(a, b);
}

}  // namespace
