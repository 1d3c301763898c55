using Clumsy.Sim.Missions;

namespace Clumsy.Sim.Tests;

/// <summary>
/// A parameter the movements, the paths or the vehicle refuse becomes a mission error from the facts the
/// check carries (ParameterRange), not from its message taken apart: the problem is the check's own sentence.
/// </summary>
public sealed class MissionParameterErrorTests
{
    public static TheoryData<string, string, string> Refused => new()
    {
        { """{ "type": "wait", "duration": -1 }""", "duration", "TimedWait.duration must be between 0 and 86400000 ms" },
        { """{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": 600, "wheelbase": 50 }""", "wheelbase", "SteeringLineFollowing.wheelbase must be between 100 and 20000 mm; it is 50" },
        { """{ "type": "wait", "duration": 1, "until": [ { "type": "timeout", "ms": 100, "fail": true }, { "type": "obstacle", "distThres": 100, "staleAfter": 0 } ] }""", "until[1].staleAfter", "ObstacleCloseCheck.staleAfter must be between 1 and 60000 ms" },
        { """{ "type": "path", "basespeed": 600, "segments": [ { "type": "arc", "cx": 0, "cy": 0, "radius": 1, "startAngle": 0, "endAngle": 1 } ] }""", "segments[0]", "PathSegment.Arc: radius must be between 10 and 10000000 mm; it is 1" },
        { """{ "type": "fail", "message": "x", "after": -1 }""", "after", "after must be between 0 and 600000 ms; it is -1" },
    };

    [Theory]
    [MemberData(nameof(Refused))]
    public void ARefusedParameter_TheProblemIsTheChecksOwnSentence(string action, string field, string problem)
    {
        MissionException ex = Load($$"""{ "name": "m", "rows": [ { "name": "r", "actions": [ {{action}} ] } ] }""");

        Assert.Equal(field, ex.Field);
        Assert.Equal(problem, ex.Problem);
        Assert.IsAssignableFrom<ArgumentException>(ex.InnerException);
        Assert.DoesNotContain("(Parameter", ex.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void ARefusedVehicleOption_NamesItsField()
    {
        MissionException ex = Load("""{ "name": "m", "vehicle": { "maxSpeed": 0 }, "rows": [ { "actions": [ { "type": "wait", "duration": 1 } ] } ] }""");

        Assert.Equal("vehicle.maxSpeed", ex.Field);
        Assert.Equal("MaxSpeed = 0 is out of range; it must be between 1 and 20000 mm/s", ex.Problem);
    }

    private static MissionException Load(string content)
    {
        using var temp = new TempFolder();
        string path = temp.Write("m.json", content);
        var runner = new MissionRunner(new MissionRunOptions { MissionPath = path, VirtualTime = true, OutputDirectory = Path.Combine(temp.Path, "out") }, new StringWriter());
        return Assert.Throws<MissionException>(() => runner.Run());
    }
}
