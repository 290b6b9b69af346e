// libFuzzer target: deck text through the tokenizer and the keyword parser. Any outcome but a
// DeckError or SettingsError (a crash, a hang, another exception, undefined behaviour under the
// sanitizers) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "config/deck.h"
#include "config/settings.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    osao::Settings settings;
    osao::apply_settings(osao::tokenize_deck(text, "fuzz.deck"), settings);
    const std::string pattern = osao::output_pattern(settings);
    if (!pattern.empty()) osao::output_name(pattern, -9223372036854775807LL - 1);
  } catch (const osao::DeckError&) {
  } catch (const osao::SettingsError&) {
  }
  return 0;
}
