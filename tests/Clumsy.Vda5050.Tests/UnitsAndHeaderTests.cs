using System.Globalization;

namespace Clumsy.Vda5050.Tests;

/// <summary>Units at the edge, and the header of outgoing messages.</summary>
public sealed class UnitsAndHeaderTests
{
    [Fact]
    public void Units_MetresAndMillimetres_ConvertBothWays()
    {
        Assert.Equal(1500, Units.ToMillimetres(1.5));
        Assert.Equal(0.6, Units.ToMetres(600));
        Assert.Equal(-2.25, Units.ToMetres(Units.ToMillimetres(-2.25)));
    }

    [Theory]
    [InlineData(0, 0)]
    [InlineData(3 * Math.PI / 2, -Math.PI / 2)]
    [InlineData(-3 * Math.PI / 2, Math.PI / 2)]
    [InlineData(7.0, 7.0 - (2 * Math.PI))]
    public void Units_NormalizeAngle_WrapsIntoMinusPiPi(double input, double expected)
    {
        double a = Units.NormalizeAngle(input);
        Assert.InRange(a, -Math.PI, Math.PI);
        Assert.Equal(expected, a, 12);
    }

    [Fact]
    public void Units_AngleDifference_TakesTheShortWayRound()
    {
        Assert.Equal(-0.2, Units.AngleDifference(Math.PI - 0.1, -Math.PI + 0.1), 12);
        Assert.Equal(0.2, Units.AngleDifference(-Math.PI + 0.1, Math.PI - 0.1), 12);
    }

    [Fact]
    public void Header_IdsCountPerTopic_FromZero_AndTheFieldsAreFilled()
    {
        var stamper = new HeaderStamper("Acme", "agv7", "2.0.0");
        Assert.Equal(0, stamper.Stamp(new State(), "state").HeaderId);
        Assert.Equal(1, stamper.Stamp(new State(), "state").HeaderId);
        Connection c = stamper.Stamp(new Connection(), "connection");
        Assert.Equal(0, c.HeaderId);
        Assert.Equal(2, stamper.Stamp(new State(), "state").HeaderId);
        Assert.Equal(("Acme", "agv7", "2.0.0"), (c.Manufacturer, c.SerialNumber, c.Version));
    }

    [Fact]
    public void Header_Timestamp_IsIsoUtc_AndNeverGoesBackwards()
    {
        var time = new SteppingTime(new DateTimeOffset(2024, 5, 1, 12, 0, 0, 123, TimeSpan.FromHours(2)));
        var stamper = new HeaderStamper("Acme", "agv7", time: time);
        string t1 = stamper.Stamp(new State(), "state").Timestamp;
        Assert.Equal("2024-05-01T10:00:00.123Z", t1);
        time.Now -= TimeSpan.FromSeconds(5); // the wall clock steps back
        string t2 = stamper.Stamp(new State(), "state").Timestamp;
        Assert.Equal(t1, t2);
        time.Now += TimeSpan.FromSeconds(10);
        string t3 = stamper.Stamp(new State(), "state").Timestamp;
        Assert.Equal("2024-05-01T10:00:05.123Z", t3);
        Assert.True(DateTimeOffset.Parse(t3, CultureInfo.InvariantCulture) > DateTimeOffset.Parse(t2, CultureInfo.InvariantCulture));
    }

    private sealed class SteppingTime(DateTimeOffset start) : TimeProvider
    {
        public DateTimeOffset Now { get; set; } = start;

        public override DateTimeOffset GetUtcNow() => Now;
    }
}
