// Text shown to a user that may hold bytes from their input (a binary file given as a config,
// a request body): escaped so a message stays one printable line, and cut to a bounded length.
#ifndef HRC_BASE_TEXT_H_
#define HRC_BASE_TEXT_H_

#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace hrc {

// Returns `text` fit for a one-line message: valid UTF-8 is kept, every control character
// (newlines included) and every byte that is not valid UTF-8 becomes \xNN, and a result over
// `max_bytes` keeps its start and its end (where a message states its rule) around
// " ... [N bytes cut] ... ".
std::string PrintableLine(std::string_view text, size_t max_bytes = 1000);

// Returns `s` without leading and trailing blanks (spaces, tabs, carriage returns).
std::string TrimBlanks(const std::string& s);

// Returns the comma-separated cells of one CSV line, each trimmed (a trailing comma gives an
// empty last cell). Cells are not quoted: the toolkit's CSV inputs hold names and numbers.
std::vector<std::string> SplitCsvLine(const std::string& line);

// Calls `visit(line_no, cells)` for every line of the CSV `text` that is neither blank nor a
// comment (starting with #), with its 1-based line number and its cells (SplitCsvLine).
void ForEachCsvLine(const std::string& text,
                    const std::function<void(int, const std::vector<std::string>&)>& visit);

}  // namespace hrc

#endif  // HRC_BASE_TEXT_H_
