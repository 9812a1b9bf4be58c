// facefit compare on the command line: the table and CSV columns, Ceres against the closed form
// on the same linear problem, a variant that cannot run reported in its row, exit code 2 for
// unknown variants and for an output that would overwrite an input.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "support/test_data.h"

namespace facefit {
namespace {

using testing::FacefitBinary;
using testing::RunCommand;

const char kCsvHeader[] =
    "variant,solver,linear_solver,energy,loss,seconds,iterations,final_energy,"
    "max_rel_diff_vs_reference,mean_abs_diff_vs_reference,gt_mean_error,gt_p95_error,status";

// The rows of the CSV (header first), fields split at commas (the tests' statuses have none).
std::vector<std::vector<std::string>> ReadCsv(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(testing::ReadFile(path));
  std::string line;
  while (std::getline(lines, line)) {
    std::vector<std::string> fields;
    std::string field;
    std::istringstream cells(line);
    while (std::getline(cells, field, ',')) fields.push_back(field);
    if (!line.empty() && line.back() == ',') fields.push_back("");
    rows.push_back(fields);
  }
  return rows;
}

// A 600-vertex synthetic face template and a small scan of a random face in its topology, with
// ground truth; made once for the suite.
class CompareCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(testing::MakeTempDir("compare_cli"));
    const std::string facefit = FacefitBinary();
    std::string output;
    ASSERT_EQ(RunCommand(facefit + " synth-template --resolution=600 --out_mesh=" + *dir_ +
                             "/template.obj",
                         &output),
              0)
        << output;
    ASSERT_EQ(RunCommand(facefit +
                             " synth-scan --seed=3 --resolution=600 --scanner_rows=150 "
                             "--scanner_cols=200 --scanner_pixel_mm=2.2 --out_dir=" +
                             *dir_ + "/case",
                         &output),
              0)
        << output;
  }
  static void TearDownTestSuite() { delete dir_; }

  static std::string Inputs() {
    return " --template=" + *dir_ + "/template.obj --scan=" + *dir_ + "/case/scan.ply";
  }
  static std::string* dir_;
};
std::string* CompareCli::dir_ = nullptr;

TEST_F(CompareCli, TableAndCsvShowEveryVariantAndCeresAgreesWithTheClosedForm) {
  const std::string csv = *dir_ + "/table.csv";
  const std::vector<std::string> variants = {"linear_cholmod",
                                             "linear_ldlt",
                                             "linear_ceres_sparse_normal_cholesky",
                                             "linear_ceres_dense_qr",
                                             "linear_ceres_iterative_schur",
                                             "fit_reference",
                                             "fit_huber@0.02"};
  std::string list;
  for (const std::string& v : variants) list += (list.empty() ? "" : ",") + v;
  std::string output;
  ASSERT_EQ(RunCommand(FacefitBinary() + " compare" + Inputs() + " --ground_truth=" + *dir_ +
                           "/case/ground_truth.ply --variants=" + list + " --out_csv=" + csv,
                       &output),
            0)
      << output;

  // The printed table: its header, then one line per variant in the order asked for.
  const size_t header = output.find("variant ");
  ASSERT_NE(header, std::string::npos) << output;
  size_t at = header;
  for (const std::string& v : variants) {
    const size_t line = output.find("\n" + v + " ", at);
    ASSERT_NE(line, std::string::npos) << v << " missing or out of order in\n" << output;
    at = line + 1;
  }
  EXPECT_NE(output.find("3 of 3 rows agree to 1e-06"), std::string::npos) << output;

  const auto rows = ReadCsv(csv);
  ASSERT_EQ(rows.size(), variants.size() + 1);
  std::string header_line;
  for (const std::string& f : rows[0]) header_line += (header_line.empty() ? "" : ",") + f;
  EXPECT_EQ(header_line, kCsvHeader);
  std::map<std::string, std::vector<std::string>> by_variant;
  for (size_t r = 1; r < rows.size(); ++r) {
    ASSERT_EQ(rows[r].size(), 13u) << "row " << r;
    EXPECT_EQ(rows[r][0], variants[r - 1]);
    by_variant[rows[r][0]] = rows[r];
  }
  const double reference_energy = std::stod(by_variant["linear_cholmod"][7]);
  for (const std::string v : {"linear_ldlt", "linear_ceres_sparse_normal_cholesky",
                              "linear_ceres_dense_qr", "linear_ceres_iterative_schur"}) {
    const auto& row = by_variant[v];
    EXPECT_LE(std::stod(row[8]), 1e-6) << v;
    EXPECT_NEAR(std::stod(row[7]), reference_energy, 1e-9 * reference_energy) << v;
    EXPECT_EQ(row[12], "ok: agrees to 1e-6") << v;
    EXPECT_FALSE(row[10].empty()) << v << ": ground truth given, error missing";
  }
  EXPECT_EQ(by_variant["linear_ceres_dense_qr"][1], "ceres");
  EXPECT_EQ(by_variant["linear_ceres_dense_qr"][2], "dense_qr");
  EXPECT_EQ(by_variant["linear_ldlt"][1], "closed_form");
  EXPECT_EQ(by_variant["linear_ldlt"][2], "ldlt");
  EXPECT_EQ(by_variant["fit_reference"][12], "reference");
  EXPECT_EQ(std::stod(by_variant["fit_reference"][8]), 0.0);
  // The robust loss changes the fit: it is a different result, and a valid one.
  const auto& huber = by_variant["fit_huber@0.02"];
  EXPECT_EQ(huber[4], "huber");
  EXPECT_EQ(huber[12], "ok");
  EXPECT_GT(std::stod(huber[8]), 1e-6);
  EXPECT_GT(std::stod(huber[10]), 0.0);
  EXPECT_LE(std::stod(huber[10]), std::stod(huber[11]));  // Mean <= p95.
}

TEST_F(CompareCli, WithoutGroundTruthTheErrorCellsAreEmpty) {
  const std::string csv = *dir_ + "/no_truth.csv";
  std::string output;
  ASSERT_EQ(RunCommand(FacefitBinary() + " compare" + Inputs() +
                           " --variants=linear_cholmod,linear_cg --out_csv=" + csv,
                       &output),
            0)
      << output;
  const auto rows = ReadCsv(csv);
  ASSERT_EQ(rows.size(), 3u);
  for (size_t r = 1; r < rows.size(); ++r) {
    ASSERT_EQ(rows[r].size(), 13u);
    EXPECT_EQ(rows[r][10], "");
    EXPECT_EQ(rows[r][11], "");
  }
  EXPECT_EQ(rows[2][0], "linear_cg");
  EXPECT_LE(std::stod(rows[2][8]), 1e-6);  // CG to 1e-10 residual agrees with CHOLMOD.
  EXPECT_GT(std::stoi(rows[2][6]), 1);     // ... after many iterations.
}

// Dense QR refuses templates above 2000 vertices: its row says so and the next row still runs.
TEST(CompareCliLarge, AVariantThatCannotRunSaysSoInItsRowAndTheTableGoesOn) {
  const std::string dir = testing::MakeTempDir("compare_cli_large");
  const std::string facefit = FacefitBinary();
  std::string output;
  ASSERT_EQ(
      RunCommand(facefit + " synth-template --resolution=2100 --out_mesh=" + dir + "/template.obj",
                 &output),
      0)
      << output;
  ASSERT_EQ(RunCommand(facefit +
                           " synth-scan --seed=4 --resolution=2100 --scanner_rows=150 "
                           "--scanner_cols=200 --scanner_pixel_mm=2.2 --out_dir=" +
                           dir + "/case",
                       &output),
            0)
      << output;
  const std::string csv = dir + "/table.csv";
  ASSERT_EQ(RunCommand(facefit + " compare --template=" + dir + "/template.obj --scan=" + dir +
                           "/case/scan.ply --variants=linear_ceres_dense_qr,linear_ldlt "
                           "--out_csv=" +
                           csv,
                       &output),
            0)
      << output;
  const auto rows = ReadCsv(csv);
  ASSERT_EQ(rows.size(), 3u);
  ASSERT_EQ(rows[1].size(), 13u);
  EXPECT_EQ(rows[1][0], "linear_ceres_dense_qr");
  EXPECT_EQ(rows[1][12].rfind("skipped: ", 0), 0u) << rows[1][12];
  EXPECT_EQ(rows[1][8], "");  // No result, no difference.
  EXPECT_EQ(rows[2][0], "linear_ldlt");
  EXPECT_EQ(rows[2][12], "ok: agrees to 1e-6");
}

TEST_F(CompareCli, UnknownVariantIsRefusedByName) {
  std::string output;
  EXPECT_EQ(RunCommand(FacefitBinary() + " compare" + Inputs() +
                           " --variants=linear_cholmod,linear_qr_magic",
                       &output),
            2)
      << output;
  EXPECT_NE(output.find("linear_qr_magic"), std::string::npos) << output;
  EXPECT_NE(output.find("--variants"), std::string::npos) << output;
}

TEST_F(CompareCli, OutputCsvEqualToAnInputIsRefused) {
  const std::string scan = *dir_ + "/case/scan.ply";
  const std::string before = testing::ReadFile(scan);
  std::string output;
  EXPECT_EQ(RunCommand(FacefitBinary() + " compare" + Inputs() +
                           " --variants=linear_cholmod --out_csv=" + scan,
                       &output),
            2)
      << output;
  EXPECT_EQ(testing::ReadFile(scan), before);
}

}  // namespace
}  // namespace facefit
