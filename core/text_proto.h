// Small state files in Protobuf text format (idl/state.proto): readable with
// `cat`, and errors that name the file, line and column.
#ifndef MTQ_CORE_TEXT_PROTO_H_
#define MTQ_CORE_TEXT_PROTO_H_

#include <string>

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/message.h>

namespace mtq {

// Keeps protobuf's first parse error as "file:line:col: message".
class TextParseCollector : public google::protobuf::io::ErrorCollector {
 public:
  explicit TextParseCollector(std::string file) : file_(std::move(file)) {}
  void AddError(int line, google::protobuf::io::ColumnNumber column,
                const std::string& message) override;
  void AddWarning(int, google::protobuf::io::ColumnNumber, const std::string&) override {}
  std::string First(const std::string& fallback) const;  // fallback: no error recorded

 private:
  std::string file_;
  std::string first_;
};

// Parses `text` into *m. Returns "" or "file:line:col: message" (file = `file`).
std::string ParseTextProto(const std::string& text, const std::string& file,
                           google::protobuf::Message* m);

// "# <header>\n" then the message in text format.
std::string TextProto(const google::protobuf::Message& m, const std::string& header);

}  // namespace mtq

#endif  // MTQ_CORE_TEXT_PROTO_H_
