#include "hrc/twin/cell_expr.h"

#include <gtest/gtest.h>

namespace hrc {
namespace {

// names for the tests: fluents x (0) and y (1), parameter cap (0), constant A (0) and none (-1)
ExprName Lookup(const std::string& name) {
  if (name == "x") return {ExprName::kFluent, 0, 0};
  if (name == "y") return {ExprName::kFluent, 1, 0};
  if (name == "cap") return {ExprName::kParameter, 0, 0};
  if (name == "A") return {ExprName::kConstant, 0, 0};
  if (name == "none") return {ExprName::kConstant, 0, -1};
  return {};
}

double Value(const std::string& text, int x, int y, double cap = 6) {
  const int fluents[2] = {x, y};
  return Expr::Parse(text, Lookup).Bind({cap}).Eval(fluents);
}

TEST(CellExprTest, ArithmeticFollowsTheUsualPrecedence) {
  EXPECT_EQ(Value("1 + 2 * 3", 0, 0), 7);
  EXPECT_EQ(Value("(1 + 2) * 3", 0, 0), 9);
  EXPECT_EQ(Value("x - y - 1", 5, 2), 2);  // left to right
  EXPECT_EQ(Value("-x + 4", 3, 0), 1);
  EXPECT_EQ(Value("x / cap", 3, 0), 0.5);
  EXPECT_EQ(Value("max(x, y) + min(x, y)", 4, 9), 13);
}

TEST(CellExprTest, ComparisonsGiveOneOrZero) {
  EXPECT_EQ(Value("x < cap", 5, 0), 1);
  EXPECT_EQ(Value("x < cap", 6, 0), 0);
  EXPECT_EQ(Value("x <= cap", 6, 0), 1);
  EXPECT_EQ(Value("x == A", 0, 0), 1);
  EXPECT_EQ(Value("y == none", 0, -1), 1);
  EXPECT_EQ(Value("y != none", 0, -1), 0);
  EXPECT_EQ(Value("x >= y", 2, 3), 0);
  EXPECT_EQ(Value("x > y - 2", 2, 3), 1);
  // a comparison is a number: a fraction of a capacity, a flag times a count
  EXPECT_EQ(Value("(x == A) * y", 0, 7), 7);
}

TEST(CellExprTest, DivisionByZeroIsZero) {
  // "(need - started) / need" is 0 for an order that needs none
  EXPECT_EQ(Value("(cap - x) / cap", 0, 0, 0), 0);
  EXPECT_EQ(Value("x / 0", 3, 0), 0);
}

TEST(CellExprTest, ParametersMustBeBoundBeforeEvaluation) {
  const int fluents[2] = {0, 0};
  const Expr e = Expr::Parse("x + cap", Lookup);
  EXPECT_THROW(e.Eval(fluents), std::logic_error);
  EXPECT_EQ(e.Bind({2}).Eval(fluents), 2);
}

TEST(CellExprTest, ReportsWhatItReads) {
  const Expr e = Expr::Parse("x * cap + 1", Lookup);
  EXPECT_TRUE(e.ReadsFluents());
  EXPECT_FALSE(e.Divides());
  std::vector<int> fs;
  Expr::Parse("x + y / 2", Lookup).Fluents(&fs);
  EXPECT_EQ(fs, (std::vector<int>{0, 1}));
  EXPECT_TRUE(Expr::Parse("x + y / 2", Lookup).Divides());
  EXPECT_FALSE(Expr::Parse("cap + 1", Lookup).ReadsFluents());
}

TEST(CellExprTest, MalformedTextIsRefusedNamingWhereAndWhat) {
  struct Case {
    const char* text;
    const char* says;
  } cases[] = {
      {"x >", "expected a number or a name at character 4"},
      {"x + z", "unknown name 'z' at character 5"},
      {"(x + 1", "expected ')'"},
      {"max(x)", "expected ',' in max(a, b)"},
      {"x $ 2", "unexpected '$' at character 3"},
      {"", "expected a number or a name"},
      {"x + 1 )", "unexpected ')'"},
  };
  for (const Case& c : cases) {
    try {
      Expr::Parse(c.text, Lookup);
      ADD_FAILURE() << c.text << ": accepted";
    } catch (const ExprError& e) {
      EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << e.what();
    }
  }
  // nesting deeper than the evaluation stack
  std::string right = "1";
  for (int i = 0; i < kMaxExprStack + 2; ++i) right = "1 + (" + right + ")";
  EXPECT_THROW(Expr::Parse(right, Lookup), ExprError);
}

}  // namespace
}  // namespace hrc
