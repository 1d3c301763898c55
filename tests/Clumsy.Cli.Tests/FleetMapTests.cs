using System.Text;
using System.Text.Json.Nodes;
using Clumsy.Sim.Cli;
using Clumsy.Sim.Fleet;

namespace Clumsy.Vda5050.Tests;

/// <summary>The fleet command's <c>--map</c>: start poses and the map id, every mistake refused by place.</summary>
public sealed class FleetMapTests
{
    private static FleetMap Parse(string json) => FleetMap.Parse("hall.json", Encoding.UTF8.GetBytes(json));

    [Fact]
    public void AGoodMap_GivesTheMapIdAndEachStartInOrder()
    {
        FleetMap m = Parse("""{ "mapId": "hall1", "vehicles": [ { "serial": "a", "x": 1.5, "y": -2, "theta": 3.14 }, { "serial": "b", "x": 0, "y": 4 } ] }""");
        Assert.Equal("hall1", m.MapId);
        Assert.Equal([new FleetStart("a", 1.5, -2, 3.14), new FleetStart("b", 0, 4, 0)], m.Starts);
        Assert.Equal(new FleetStart("b", 0, 4, 0), m.StartOf("b"));
        Assert.Contains("no start pose for vehicle 'c' (it has: a, b)", Assert.Throws<FormatException>(() => m.StartOf("c")).Message, StringComparison.Ordinal);
        Assert.Equal("map", Parse("""{ "vehicles": [ { "serial": "a", "x": 0, "y": 0 } ] }""").MapId);
    }

    [Theory]
    [InlineData("""{ "vehicles": [ { "serial": "a", "x": 0, "y": 0 } ], }""", "not valid JSON (line 1")]
    [InlineData("""[ 1 ]""", "the file must be a JSON object; it is array")]
    [InlineData("""{ "mapid": "x", "vehicles": [] }""", "unknown key 'mapid' (known: mapId, vehicles)")]
    [InlineData("""{ "mapId": "x" }""", "'vehicles' is missing")]
    [InlineData("""{ "vehicles": [] }""", "'vehicles' is empty")]
    [InlineData("""{ "vehicles": [ { "x": 0, "y": 0 } ] }""", "vehicles[0].serial is missing")]
    [InlineData("""{ "vehicles": [ { "serial": "", "x": 0, "y": 0 } ] }""", "vehicles[0].serial must be a non-empty string")]
    [InlineData("""{ "vehicles": [ { "serial": "a", "y": 0 } ] }""", "vehicles[0].x is missing")]
    [InlineData("""{ "vehicles": [ { "serial": "a", "x": "1", "y": 0 } ] }""", "vehicles[0].x must be a finite number within ±1000000; it is \"1\"")]
    [InlineData("""{ "vehicles": [ { "serial": "a", "x": 1e7, "y": 0 } ] }""", "vehicles[0].x must be a finite number within ±1000000")]
    [InlineData("""{ "vehicles": [ { "serial": "a", "x": 0, "y": 0, "heading": 1 } ] }""", "vehicles[0] has an unknown key 'heading'")]
    [InlineData("""{ "vehicles": [ { "serial": "a", "x": 0, "y": 0 }, { "serial": "a", "x": 0, "y": 3 } ] }""", "vehicles[1].serial 'a' is given twice")]
    [InlineData("""{ "vehicles": [ { "serial": "a", "x": 0, "x": 1, "y": 0 } ] }""", "not valid JSON")]
    public void ABadMap_IsRefusedNamingTheFileAndThePlace(string json, string fragment)
    {
        FormatException e = Assert.Throws<FormatException>(() => Parse(json));
        Assert.StartsWith("hall.json: ", e.Message, StringComparison.Ordinal);
        Assert.Contains(fragment, e.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void AMissingOrHugeFile_IsRefusedByName()
    {
        string missing = Path.Combine(Path.GetTempPath(), $"no-map-{Guid.NewGuid():N}.json");
        Assert.Contains(missing + ": the map file cannot be read", Assert.Throws<FormatException>(() => FleetMap.Load(missing)).Message, StringComparison.Ordinal);
        string huge = Path.Combine(Path.GetTempPath(), $"huge-map-{Guid.NewGuid():N}.json");
        File.WriteAllBytes(huge, new byte[FleetMap.MaxBytes + 10]);
        try
        {
            Assert.Contains("larger than", Assert.Throws<FormatException>(() => FleetMap.Load(huge)).Message, StringComparison.Ordinal);
        }
        finally
        {
            File.Delete(huge);
        }
    }

    [Fact]
    public void TheCommand_RefusesABadMapOrAVehicleTheMapLacks_WithExitCode2_BeforeStartingAnything()
    {
        string file = Path.Combine(Path.GetTempPath(), $"map-{Guid.NewGuid():N}.json");
        File.WriteAllText(file, """{ "vehicles": [ { "serial": "sim1", "x": 0, "y": 0 } ] }""");
        try
        {
            var error = new StringWriter();
            Assert.Equal(2, MissionCli.Run(["fleet", "--map", file, "--vehicles", "2", "--broker-port", TestBroker.FreePort().ToString(System.Globalization.CultureInfo.InvariantCulture)], new StringWriter(), error));
            Assert.Contains("the map has no start pose for vehicle 'sim2'", error.ToString(), StringComparison.Ordinal);

            File.WriteAllText(file, "{ \"vehicles\": 3 }");
            error = new StringWriter();
            Assert.Equal(2, MissionCli.Run(["fleet", "--map", file], new StringWriter(), error));
            Assert.Contains("vehicles must be a JSON array", error.ToString(), StringComparison.Ordinal);
        }
        finally
        {
            File.Delete(file);
        }
    }

    [Fact]
    public async Task TheCommand_StartsEachVehicleWhereTheMapPutsIt_OnTheMapsId()
    {
        string file = Path.Combine(Path.GetTempPath(), $"map-{Guid.NewGuid():N}.json");
        File.WriteAllText(file, """{ "mapId": "hall1", "vehicles": [ { "serial": "north", "x": 2, "y": 10, "theta": 1.5707963 }, { "serial": "south", "x": -4, "y": -1 } ] }""");
        int port = TestBroker.FreePort();
        using var stop = new CancellationTokenSource();
        Task<int> run = Task.Run(() => MissionCli.Run(["fleet", "--map", file, "--broker-port", port.ToString(System.Globalization.CultureInfo.InvariantCulture), "--watchdog-ms", "5000"], new StringWriter(), new StringWriter(), cancellation: stop.Token));
        try
        {
            Observer? master = null;
            for (int i = 0; master is null; i++)
            {
                try
                {
                    master = await Observer.ConnectAsync(port, "uagv/v2/Clumsy/+/visualization");
                }
                catch (Exception) when (i < 100 && !run.IsCompleted)
                {
                    await Task.Delay(100);
                }
            }

            await using (master)
            {
                // The serials are the map's; each visualization (every second: a state may have gone out
                // before the subscription, and the next is 30 s away) puts its vehicle at its start, on hall1.
                foreach ((string serial, double x, double y) in new[] { ("north", 2.0, 10.0), ("south", -4.0, -1.0) })
                {
                    JsonNode state = JsonNode.Parse((await master.WaitFor(s => s.Topic == $"uagv/v2/Clumsy/{serial}/visualization", 30)).Payload)!;
                    JsonNode pos = state["agvPosition"]!;
                    Assert.Equal("hall1", (string?)pos["mapId"]);
                    Assert.InRange((double)pos["x"]!, x - 0.02, x + 0.02);
                    Assert.InRange((double)pos["y"]!, y - 0.02, y + 0.02);
                }
            }
        }
        finally
        {
            await stop.CancelAsync();
            Assert.Equal(0, await run.WaitAsync(TimeSpan.FromSeconds(60)));
            File.Delete(file);
        }
    }
}
