// models/base/quantity.h: three significant digits in the unit that fits.
#include "models/base/quantity.h"

#include <gtest/gtest.h>

#include <limits>

namespace calib {
namespace {

TEST(SignificantDigits, ThreeDigitsWithoutAnExponent) {
  EXPECT_EQ(SignificantDigits(2647), "2647");
  EXPECT_EQ(SignificantDigits(54.49), "54.5");
  EXPECT_EQ(SignificantDigits(0.5), "0.500");
  EXPECT_EQ(SignificantDigits(-0.001234), "-0.00123");
  EXPECT_EQ(SignificantDigits(1.5, 2), "1.5");
}

TEST(SignificantDigits, RoundingUpToTheNextPowerOfTenKeepsThreeDigits) {
  EXPECT_EQ(SignificantDigits(9.996), "10.0");
  EXPECT_EQ(SignificantDigits(99.96), "100");
  EXPECT_EQ(SignificantDigits(-0.09996), "-0.100");
}

TEST(SignificantDigits, ZeroAndNonFinite) {
  EXPECT_EQ(SignificantDigits(0.0), "0");
  EXPECT_EQ(SignificantDigits(-0.0), "0");
  EXPECT_EQ(SignificantDigits(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(SignificantDigits(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(SignificantDigits(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(Length, TheUnitThatFits) {
  EXPECT_EQ(Length(12.6e-6), "12.6 µm");
  EXPECT_EQ(Length(0.01139), "11.4 mm");
  EXPECT_EQ(Length(0.000546), "546 µm");
  EXPECT_EQ(Length(2.647), "2.65 m");
  EXPECT_EQ(Length(31.7), "31.7 m");
  EXPECT_EQ(Length(4.2e-9), "0.00420 µm");
}

TEST(Length, TheUnitIsChosenOnTheRoundedValue) {
  EXPECT_EQ(Length(0.0009996), "1.00 mm");
  EXPECT_EQ(Length(0.99996), "1.00 m");
  EXPECT_EQ(Length(0.0009994), "999 µm");
}

TEST(Length, ZeroNegativeAndNonFinite) {
  EXPECT_EQ(Length(0.0), "0 m");
  EXPECT_EQ(Length(-0.00855), "-8.55 mm");
  EXPECT_EQ(Length(-3.0e-5), "-30.0 µm");
  EXPECT_EQ(Length(std::numeric_limits<double>::quiet_NaN()), "nan m");
  EXPECT_EQ(Length(std::numeric_limits<double>::infinity()), "inf m");
}

TEST(Angle, MilliradiansBelowAHundredthOfARadianElseDegrees) {
  EXPECT_EQ(Angle(1.937e-4), "0.194 mrad");
  EXPECT_EQ(Angle(0.00327), "3.27 mrad");
  EXPECT_EQ(Angle(0.0218166), "1.25 deg");
  EXPECT_EQ(Angle(-M_PI), "-180 deg");
  EXPECT_EQ(Angle(0.0), "0 deg");
  EXPECT_EQ(Angle(std::numeric_limits<double>::quiet_NaN()), "nan deg");
}

}  // namespace
}  // namespace calib
