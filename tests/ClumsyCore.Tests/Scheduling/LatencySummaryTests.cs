using System.Globalization;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>The one-line form of a <see cref="LatencySummary"/>, as the benchmarks and logs print it.</summary>
public sealed class LatencySummaryTests
{
    [Fact]
    public void ToString_SaysNoSamples_WhenThereAreNone()
    {
        Assert.Equal("no samples", default(LatencySummary).ToString());
    }

    [Fact]
    public void ToString_GivesEachFigureInMicroseconds_AndTheCount()
    {
        CultureInfo saved = CultureInfo.CurrentCulture;
        CultureInfo.CurrentCulture = CultureInfo.InvariantCulture; // the figures follow the current culture: fix it here
        try
        {
            var summary = new LatencySummary(Count: 3, MinNs: 1_500, MeanNs: 2_200.0, P50Ns: 2_000, P99Ns: 3_100, P999Ns: 3_500, MaxNs: 4_000);

            Assert.Equal("min 1.5 µs, mean 2.2 µs, p50 2.0 µs, p99 3.1 µs, p99.9 3.5 µs, max 4.0 µs (n=3)", summary.ToString());
        }
        finally
        {
            CultureInfo.CurrentCulture = saved;
        }
    }
}
