// Writing CSV text fields (RFC 4180), shared by every CSV the project writes.
#ifndef MRTA_CSV_HPP
#define MRTA_CSV_HPP

#include <string>
#include <string_view>

namespace mrta {

// A CSV field, quoted (RFC 4180) when it holds a comma, a quote, a carriage
// return or a line feed; as is otherwise.
std::string csv_field(std::string_view text);

}  // namespace mrta

#endif  // MRTA_CSV_HPP
