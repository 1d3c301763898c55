using Xunit.Abstractions;

namespace Clumsy.Sim.Tests;

/// <summary>In virtual time a run is a function of its seed.</summary>
public sealed class DeterminismTests(ITestOutputHelper output)
{
    [Fact]
    public void SameSeed_SameRun()
    {
        LineRun a = Sim.RunLine(0, 0, 3000, 4000, 600, seed: 42);
        LineRun b = Sim.RunLine(0, 0, 3000, 4000, 600, seed: 42);
        output.WriteLine($"run 1: {a}");
        output.WriteLine($"run 2: {b}");

        Assert.Equal(a.End, b.End); // exact double equality, timestamp included
        Assert.Equal(a.Ticks, b.Ticks);
        Assert.Equal(a.Samples, b.Samples);
    }

    [Fact]
    public void OtherSeed_OtherNoise()
    {
        LineRun a = Sim.RunLine(0, 0, 5000, 0, 600, seed: 1);
        LineRun b = Sim.RunLine(0, 0, 5000, 0, 600, seed: 2);

        Assert.NotEqual(a.End, b.End);
    }
}
