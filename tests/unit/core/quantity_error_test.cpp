#include "auvsurvey/core/quantity_error.hpp"

#include <gtest/gtest.h>

using namespace auvsurvey;

// A library caller reads the quantity's words; the tool (cli::Tool::run)
// writes its option from quantity() and rest() instead (cli/survey/0012).
TEST(QuantityError, NamesTheQuantityInWords) {
  try {
    throw QuantityError("tile margin", " must be 0 or a positive length");
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "tile margin must be 0 or a positive length");
    const auto* q = dynamic_cast<const QuantityError*>(&e);
    ASSERT_NE(q, nullptr);
    EXPECT_EQ(q->quantity(), "tile margin");
    EXPECT_EQ(q->rest(), " must be 0 or a positive length");
  }
}
