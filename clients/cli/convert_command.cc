// `servotune convert IN --out OUT [--to FORMAT] [--var NAME] [--freq-unit UNIT]`: an FRF file
// from one format to another (clients/formats/frf_file.h: json, pb, csv, uff, uff58b, mat,
// mat73; the output format from --to or OUT's extension). With `--type MESSAGE` it converts any
// servotune message between protobuf JSON and binary (.pb), e.g. a large request.
#include <google/protobuf/message.h>

#include <iostream>
#include <memory>

#include "commands.h"
#include "servotune/formats/frf_file.h"
#include "servotune/formats/message_file.h"

namespace servotune::cli {
namespace {

int ConvertMessage(const std::string& type, const std::string& in, const std::string& out) {
  std::unique_ptr<google::protobuf::Message> message = formats::NewMessage(type);
  if (!message) return Fail(InvalidArgument("--type", "no message type '" + type + "'"));
  if (Status s = formats::ReadMessageFile(in, message.get()); !s.ok()) {
    return Fail(s.WithFieldPrefix("input"));
  }
  if (Status s = formats::WriteMessageFile(out, *message); !s.ok()) {
    return Fail(s.WithFieldPrefix("--out"));
  }
  std::cout << "wrote " << out << " (" << message->GetTypeName() << ")\n";
  return 0;
}

}  // namespace

int RunConvert(int argc, char** argv) {
  auto cl =
      ParseCommandLine(argc, argv, 2, {"out", "to", "var", "freq-unit", "type", "out-var"}, {});
  if (!cl.ok()) return Fail(cl.status());
  if (cl->positional.size() != 1) return Fail(InvalidArgument("input", "name one input file"));
  if (!cl->Has("out")) return Fail(InvalidArgument("--out", "the file to write is needed"));
  const std::string in = cl->positional[0], out = cl->Value("out");
  if (cl->Has("type")) return ConvertMessage(cl->Value("type"), in, out);

  StatusOr<formats::FrfFormat> format = cl->Has("to") ? formats::FrfFormatFromName(cl->Value("to"))
                                                      : formats::FrfFormatForOutput(out);
  if (!format.ok()) return Fail(format.status());
  formats::FrfReadOptions read;
  read.mat.variable = cl->Value("var");
  read.mat.frequency_unit = cl->Value("freq-unit");
  StatusOr<frf::Frf> frf = formats::ReadFrfFile(in, read);
  if (!frf.ok()) return Fail(frf.status().WithFieldPrefix("input"));
  formats::FrfWriteOptions write;
  write.mat_variable = cl->Value("out-var", "frd");
  if (Status s = formats::WriteFrfFile(out, *frf, *format, write); !s.ok()) return Fail(s);
  std::cout << "wrote " << out << " (" << formats::FrfFormatName(*format) << ", " << frf->outputs
            << " x " << frf->inputs << ", " << frf->points() << " points)\n";
  return 0;
}

}  // namespace servotune::cli
