// The analysis library version tag (keeps the library non-empty).
namespace lfdem { namespace analysis { const char* library_name() { return "lfdem_analysis"; } } }
