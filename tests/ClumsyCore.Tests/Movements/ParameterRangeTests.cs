namespace ClumsyCore.Tests.Movements;

/// <summary>
/// The one range check of movement parameters: the plain exception the movements have always thrown, with the
/// facts attached so that a mission reader never takes the message apart.
/// </summary>
public sealed class ParameterRangeTests
{
    [Theory]
    [InlineData(1.0)]
    [InlineData(5.0)]
    [InlineData(10.0)]
    public void Require_WithinTheRange_DoesNotThrow(double value) => ParameterRange.Require(value, "M", "p", 1, 10, "mm");

    [Theory]
    [InlineData(0.999)]
    [InlineData(10.001)]
    [InlineData(double.NaN)]
    public void Require_Outside_ThrowsAPlainArgumentOutOfRangeException_CarryingTheFacts(double value)
    {
        ArgumentOutOfRangeException ex = Assert.Throws<ArgumentOutOfRangeException>(() => ParameterRange.Require(value, "M", "p", 1, 10, "mm"));
        string problem = FormattableString.Invariant($"M.p must be between 1 and 10 mm; it is {value}");
        Assert.Equal("p", ex.ParamName);
        Assert.Equal(value, ex.ActualValue);
        Assert.StartsWith(problem + ".", ex.Message, StringComparison.Ordinal);
        Assert.True(ParameterRange.TryGet(ex, out ParameterRangeError? error));
        Assert.Equal(new ParameterRangeError("p", value, 1, 10, problem), error);
    }

    [Fact]
    public void Require_ANameWithANote_KeepsItAsParamName_TheErrorNamesTheParameter()
    {
        ArgumentOutOfRangeException ex = Assert.Throws<ArgumentOutOfRangeException>(
            () => ParameterRange.Require(-1, "M", "wheelbase (from the pilot)", 100, 20_000, "mm", parameter: "wheelbase"));
        Assert.Equal("wheelbase (from the pilot)", ex.ParamName);
        Assert.True(ParameterRange.TryGet(ex, out ParameterRangeError? error));
        Assert.Equal("wheelbase", error.Parameter);
        Assert.Equal("M.wheelbase (from the pilot) must be between 100 and 20000 mm; it is -1", error.Problem);
    }

    [Theory]
    [InlineData(double.NaN)]
    [InlineData(double.PositiveInfinity)]
    [InlineData(double.NegativeInfinity)]
    public void RequireFinite_NotFinite_Throws(double value)
    {
        ArgumentOutOfRangeException ex = Assert.Throws<ArgumentOutOfRangeException>(() => ParameterRange.RequireFinite(value, "M", "speed", "mm/s"));
        Assert.True(ParameterRange.TryGet(ex, out ParameterRangeError? error));
        Assert.Equal(("speed", (double?)value, (double?)null, (double?)null), (error.Parameter, error.Value, error.Min, error.Max));
        Assert.StartsWith("M.speed must be a finite number of mm/s; it is ", error.Problem, StringComparison.Ordinal);
    }

    [Fact]
    public void RequireFinite_Finite_DoesNotThrow() => ParameterRange.RequireFinite(-1e308, "M", "speed", "mm/s");

    [Fact]
    public void Invalid_IsAPlainArgumentException_CarryingTheProblem()
    {
        ArgumentException ex = ParameterRange.Invalid("x1", "M: start and end are the same point");
        Assert.IsType<ArgumentException>(ex);
        Assert.Equal("M: start and end are the same point. (Parameter 'x1')", ex.Message);
        Assert.True(ParameterRange.TryGet(ex, out ParameterRangeError? error));
        Assert.Equal(new ParameterRangeError("x1", null, null, null, "M: start and end are the same point"), error);
    }

    [Fact]
    public void TryGet_AnExceptionMadeElsewhere_IsFalse()
    {
        Assert.False(ParameterRange.TryGet(new ArgumentOutOfRangeException("p", 1.0, "M.p is wrong."), out ParameterRangeError? error));
        Assert.Null(error);
    }

    [Fact]
    public void Movements_ThrowThroughIt_WithTheirRange()
    {
        using var vt = new VirtualTime();
        using var pilot = new ScriptedPilot(vt.Clock);

        ParameterRangeError speed = ErrorOf(() => new SteeringLineFollowing { Pilot = pilot, srcX = 0, srcY = 0, dstX = 1000, dstY = 0, basespeed = 0 }.Follow());
        Assert.Equal(("basespeed", (double?)0, (double?)-5000, (double?)5000), (speed.Parameter, speed.Value, speed.Min, speed.Max));

        ParameterRangeError wait = ErrorOf(() => new TimedWait { Pilot = pilot, duration = -1 }.Get());
        Assert.Equal(("duration", (double?)0, (double?)86_400_000), (wait.Parameter, wait.Min, wait.Max));
        Assert.Equal("TimedWait.duration must be between 0 and 86400000 ms", wait.Problem);

        ParameterRangeError same = ErrorOf(() => new SteeringLineFollowing { Pilot = pilot, srcX = 0, srcY = 0, dstX = 0, dstY = 0, basespeed = 600 }.Follow());
        Assert.Equal("dstX", same.Parameter);
        Assert.StartsWith("SteeringLineFollowing: src equals dst", same.Problem, StringComparison.Ordinal);

        ParameterRangeError radius = ErrorOf(() => PathSegment.Arc(0, 0, 1, 0, 1));
        Assert.Equal(("radius", (double?)1), (radius.Parameter, radius.Value));
    }

    private static ParameterRangeError ErrorOf(Func<object> make)
    {
        ArgumentException ex = Assert.ThrowsAny<ArgumentException>(make);
        Assert.True(ParameterRange.TryGet(ex, out ParameterRangeError? error), ex.Message);
        return error;
    }
}
