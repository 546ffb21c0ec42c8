#include "hrc/twin/cell_expr.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>

namespace hrc {
namespace {

using Op = Expr::Op;

// a recursive-descent parser writing postfix steps:
//   compare := sum [('<'|'<='|'=='|'!='|'>='|'>') sum]
//   sum     := product (('+'|'-') product)*
//   product := unary (('*'|'/') unary)*
//   unary   := '-' unary | atom
//   atom    := number | name | name '(' compare ',' compare ')' | '(' compare ')'
class Parser {
 public:
  Parser(const std::string& text, const NameLookup& lookup) : s_(text), lookup_(lookup) {}

  std::vector<Expr::Step> Run() {
    Compare();
    Blank();
    if (at_ != s_.size()) Fail("unexpected '" + std::string(1, s_[at_]) + "'");
    return out_;
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw ExprError("'" + s_ + "': " + what + " at character " + std::to_string(at_ + 1));
  }
  void Blank() {
    while (at_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[at_]))) ++at_;
  }
  bool Eat(const char* token) {
    Blank();
    const size_t n = std::char_traits<char>::length(token);
    if (s_.compare(at_, n, token) != 0) return false;
    at_ += n;
    return true;
  }
  void Emit(Op op, int index = 0, double value = 0) { out_.push_back({op, index, value}); }

  void Compare() {
    Sum();
    static const struct {
      const char* token;
      Op op;
    } kOps[] = {{"<=", Op::kLe}, {">=", Op::kGe}, {"==", Op::kEq},
                {"!=", Op::kNe}, {"<", Op::kLt},  {">", Op::kGt}};
    for (const auto& o : kOps) {
      if (Eat(o.token)) {
        Sum();
        Emit(o.op);
        return;
      }
    }
  }
  void Sum() {
    Product();
    for (;;) {
      if (Eat("+")) {
        Product();
        Emit(Op::kAdd);
      } else if (Eat("-")) {
        Product();
        Emit(Op::kSub);
      } else {
        return;
      }
    }
  }
  void Product() {
    Unary();
    for (;;) {
      if (Eat("*")) {
        Unary();
        Emit(Op::kMul);
      } else if (Eat("/")) {
        Unary();
        Emit(Op::kDiv);
      } else {
        return;
      }
    }
  }
  void Unary() {
    if (Eat("-")) {
      Unary();
      Emit(Op::kNeg);
      return;
    }
    Atom();
  }
  void Atom() {
    Blank();
    if (at_ >= s_.size()) Fail("expected a number or a name");
    const char c = s_[at_];
    if (Eat("(")) {
      Compare();
      if (!Eat(")")) Fail("expected ')'");
      return;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
      const char* begin = s_.c_str() + at_;
      char* end = nullptr;
      const double v = std::strtod(begin, &end);
      at_ += static_cast<size_t>(end - begin);
      Emit(Op::kConst, 0, v);
      return;
    }
    if (!std::isalpha(static_cast<unsigned char>(c)) && c != '_') {
      Fail("expected a number or a name, not '" + std::string(1, c) + "'");
    }
    const size_t begin = at_;
    while (at_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[at_])) ||
                               s_[at_] == '_' || s_[at_] == '.')) {
      ++at_;
    }
    const std::string name = s_.substr(begin, at_ - begin);
    if (name == "max" || name == "min") {
      if (!Eat("(")) Fail("expected '(' after " + name);
      Compare();
      if (!Eat(",")) Fail("expected ',' in " + name + "(a, b)");
      Compare();
      if (!Eat(")")) Fail("expected ')'");
      Emit(name == "max" ? Op::kMax : Op::kMin);
      return;
    }
    const ExprName n = lookup_(name);
    switch (n.kind) {
      case ExprName::kFluent:
        Emit(Op::kFluent, n.index);
        return;
      case ExprName::kParameter:
        Emit(Op::kParameter, n.index);
        return;
      case ExprName::kConstant:
        Emit(Op::kConst, 0, n.value);
        return;
      case ExprName::kUnknown:
        break;
    }
    at_ = begin;
    Fail("unknown name '" + name + "'");
  }

  const std::string& s_;
  const NameLookup& lookup_;
  size_t at_ = 0;
  std::vector<Expr::Step> out_;
};

}  // namespace

Expr Expr::Parse(const std::string& text, const NameLookup& lookup) {
  Expr e;
  e.text_ = text;
  e.steps_ = Parser(text, lookup).Run();
  // the stack the program needs
  int depth = 0, most = 0;
  for (const Step& s : e.steps_) {
    const bool push = s.op == Op::kConst || s.op == Op::kFluent || s.op == Op::kParameter;
    depth += push ? 1 : (s.op == Op::kNeg ? 0 : -1);
    most = std::max(most, depth);
  }
  if (most > kMaxExprStack) {
    throw ExprError("'" + text + "': nested deeper than " + std::to_string(kMaxExprStack));
  }
  return e;
}

Expr Expr::Bind(const std::vector<double>& parameters) const {
  Expr e = *this;
  for (Step& s : e.steps_) {
    if (s.op == Op::kParameter) s = {Op::kConst, 0, parameters.at(s.index)};
  }
  return e;
}

double Expr::Eval(const int* fluents) const {
  double stack[kMaxExprStack];
  int n = 0;
  for (const Step& s : steps_) {
    switch (s.op) {
      case Op::kConst:
        stack[n++] = s.value;
        continue;
      case Op::kFluent:
        stack[n++] = fluents[s.index];
        continue;
      case Op::kParameter:
        throw std::logic_error("Expr::Eval: '" + text_ + "' has an unbound parameter");
      case Op::kNeg:
        stack[n - 1] = -stack[n - 1];
        continue;
      default:
        break;
    }
    const double b = stack[--n], a = stack[n - 1];
    double& r = stack[n - 1];
    switch (s.op) {
      case Op::kAdd:
        r = a + b;
        break;
      case Op::kSub:
        r = a - b;
        break;
      case Op::kMul:
        r = a * b;
        break;
      case Op::kDiv:
        r = b == 0 ? 0 : a / b;
        break;
      case Op::kMax:
        r = std::max(a, b);
        break;
      case Op::kMin:
        r = std::min(a, b);
        break;
      case Op::kLt:
        r = a < b;
        break;
      case Op::kLe:
        r = a <= b;
        break;
      case Op::kEq:
        r = a == b;
        break;
      case Op::kNe:
        r = a != b;
        break;
      case Op::kGe:
        r = a >= b;
        break;
      case Op::kGt:
        r = a > b;
        break;
      default:
        break;
    }
  }
  return n > 0 ? stack[0] : 0;
}

bool Expr::ReadsFluents() const {
  return std::any_of(steps_.begin(), steps_.end(),
                     [](const Step& s) { return s.op == Op::kFluent; });
}

bool Expr::Divides() const {
  return std::any_of(steps_.begin(), steps_.end(), [](const Step& s) { return s.op == Op::kDiv; });
}

void Expr::Fluents(std::vector<int>* out) const {
  for (const Step& s : steps_) {
    if (s.op == Op::kFluent) out->push_back(s.index);
  }
}

}  // namespace hrc
