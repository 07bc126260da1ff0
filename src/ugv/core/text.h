#pragma once
// Lists in option values: "a,b,c" split, and read as integers or numbers; values
// quoted in messages, kept short.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace ugv {

/// How many characters of a user's value a message quotes (Excerpt).
inline constexpr std::size_t kMaxEchoedChars = 40;

/// `value` as an error message quotes it: unchanged up to kMaxEchoedChars
/// characters, else its first kMaxEchoedChars (a UTF-8 sequence is not split)
/// followed by "…" and its length ("123… (300 characters)"), so that a 300-digit
/// number or a line of binary keeps the message on one readable line.
std::string Excerpt(std::string_view value);

/// The items of a comma-separated list; {} for an empty text. Throws InputError
/// naming `where` for an empty item ("a,,b", "a,").
std::vector<std::string> SplitList(const std::string& text, const std::string& where);
/// SplitList, and also throws for an item given twice ("smc,smc"): a list of names.
std::vector<std::string> SplitNameList(const std::string& text, const std::string& where);
/// "1,2,3" as integers; throws InputError naming `where` for an item that is
/// not an integer or an empty list.
std::vector<int> ParseIntList(const std::string& text, const std::string& where);
/// "0.5,2" as finite numbers; throws InputError naming `where` otherwise.
std::vector<double> ParseDoubleList(const std::string& text, const std::string& where);
/// One integer / one finite number; throws InputError naming `where` otherwise.
int ParseInt(const std::string& text, const std::string& where);
long long ParseInt64(const std::string& text, const std::string& where);
double ParseDouble(const std::string& text, const std::string& where);

}  // namespace ugv
