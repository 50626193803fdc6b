#include "core/text_proto.h"

#include <google/protobuf/text_format.h>

namespace mtq {

std::string TextParseCollector::First(const std::string& fallback) const {
  return first_.empty() ? fallback : first_;
}

void TextParseCollector::AddError(int line, google::protobuf::io::ColumnNumber column,
                                  const std::string& message) {
  if (first_.empty()) {
    first_ =
        file_ + ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " + message;
  }
}

std::string ParseTextProto(const std::string& text, const std::string& file,
                           google::protobuf::Message* m) {
  google::protobuf::TextFormat::Parser parser;
  TextParseCollector errors(file);
  parser.RecordErrorsTo(&errors);
  if (parser.ParseFromString(text, m)) return "";
  return errors.First(file + ": cannot parse");
}

std::string TextProto(const google::protobuf::Message& m, const std::string& header) {
  std::string body;
  google::protobuf::TextFormat::PrintToString(m, &body);
  return "# " + header + "\n" + body;
}

}  // namespace mtq
