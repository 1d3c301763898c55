using System.Text.Json.Nodes;
using Clumsy.Sim.Cli;
using MQTTnet;

namespace Clumsy.Vda5050.Tests;

/// <summary>The simulator's <c>fleet</c> command: an embedded broker and simulated vehicles until cancelled.</summary>
public sealed class FleetCommandTests(Xunit.Abstractions.ITestOutputHelper log)
{
    [Fact]
    public async Task Fleet_StartsVehiclesOnTheEmbeddedBroker_DrivesAnOrder_AndLeavesEveryVehicleOfflineOnStop()
    {
        int port = TestBroker.FreePort();
        using var stop = new CancellationTokenSource();
        var output = new StringWriter();
        var error = new StringWriter();
        // Real time on a loaded shared machine: the watchdog waits 5 s here (its stops are tested in virtual time).
        Task<int> run = Task.Run(() => MissionCli.Run(["fleet", "--broker-port", port.ToString(System.Globalization.CultureInfo.InvariantCulture), "--vehicles", "2", "--watchdog-ms", "5000"], output, error, cancellation: stop.Token));

        try
        {
            await DriveThroughTheFleet(port, stop, run);
        }
        finally
        {
            log.WriteLine($"stdout:\n{output}\nstderr:\n{error}");
        }

        Assert.Contains("2 vehicles on the broker at 127.0.0.1:", output.ToString(), StringComparison.Ordinal);
        Assert.Equal("", error.ToString());
    }

    [Fact]
    public async Task Fleet_OnVirtualTime_DrivesAnOrder_AndSaysSo()
    {
        int port = TestBroker.FreePort();
        using var stop = new CancellationTokenSource();
        var output = new StringWriter();
        var error = new StringWriter();
        // Virtual time at 50x the wall clock: the 1 m edge takes ~2 s of the vehicle's time, and no host stall reaches its watchdog.
        Task<int> run = Task.Run(() => MissionCli.Run(["fleet", "--broker-port", port.ToString(System.Globalization.CultureInfo.InvariantCulture), "--vehicles", "2", "--virtual-time", "--pace", "50"], output, error, cancellation: stop.Token));

        try
        {
            await DriveThroughTheFleet(port, stop, run);
        }
        finally
        {
            log.WriteLine($"stdout:\n{output}\nstderr:\n{error}");
        }

        Assert.Contains("the vehicles run on virtual time, 50x the wall clock", output.ToString(), StringComparison.Ordinal);
        Assert.Equal("", error.ToString());
    }

    [Theory]
    [InlineData(new[] { "--pace", "2" }, "--pace is for --virtual-time")]
    [InlineData(new[] { "--virtual-time", "--pace", "0" }, "--pace must be greater than 0")]
    [InlineData(new[] { "--virtual-time", "--pace", "1001" }, "--pace must be greater than 0")]
    public void Fleet_RefusesAPaceWithoutVirtualTimeOrOutOfRange_BeforeStartingAnything(string[] extra, string message)
    {
        var output = new StringWriter();
        var error = new StringWriter();
        Assert.Equal(MissionCli.UsageError, MissionCli.Run(["fleet", "--broker-port", TestBroker.FreePort().ToString(System.Globalization.CultureInfo.InvariantCulture), .. extra], output, error));
        Assert.Contains(message, error.ToString(), StringComparison.Ordinal);
        Assert.DoesNotContain("vehicles on the broker", output.ToString(), StringComparison.Ordinal);
    }

    private static async Task DriveThroughTheFleet(int port, CancellationTokenSource stop, Task<int> run)
    {
        Observer? master = null;
        for (int i = 0; master is null; i++)
        {
            try
            {
                master = await Observer.ConnectAsync(port, "uagv/v2/Clumsy/#");
            }
            catch (Exception) when (i < 100 && !run.IsCompleted)
            {
                await Task.Delay(100);
            }
        }

        await using (master)
        {
            await master.WaitFor(s => s.Topic == "uagv/v2/Clumsy/sim1/connection" && (string?)JsonNode.Parse(s.Payload)!["connectionState"] == "ONLINE");
            await master.WaitFor(s => s.Topic == "uagv/v2/Clumsy/sim2/connection" && (string?)JsonNode.Parse(s.Payload)!["connectionState"] == "ONLINE");

            // sim2 starts at (0, 3) m heading +x, on map "map".
            Order order = Orders.Line("o1", 0, (0, 3), (1, 3));
            foreach (Node n in order.Nodes)
            {
                n.NodePosition!.MapId = "map";
            }

            await master.PublishAsync("uagv/v2/Clumsy/sim2/order", Vda5050Json.Serialize(new HeaderStamper("Master", "mc").Stamp(order, "order")));
            await master.WaitFor(s => s.Topic == "uagv/v2/Clumsy/sim2/state" && (string?)JsonNode.Parse(s.Payload)!["lastNodeId"] == "n1" && !(bool)JsonNode.Parse(s.Payload)!["driving"]!, 30);

            await stop.CancelAsync();
            await master.WaitFor(s => s.Topic == "uagv/v2/Clumsy/sim1/connection" && (string?)JsonNode.Parse(s.Payload)!["connectionState"] == "OFFLINE", 30);
            await master.WaitFor(s => s.Topic == "uagv/v2/Clumsy/sim2/connection" && (string?)JsonNode.Parse(s.Payload)!["connectionState"] == "OFFLINE", 30);
            Assert.Equal(0, await run.WaitAsync(TimeSpan.FromSeconds(30)));
            Assert.DoesNotContain(master.Seen, s => s.Payload.Contains("CONNECTIONBROKEN", StringComparison.Ordinal));
        }
    }

    [Fact]
    public async Task Fleet_EmbeddedBroker_GivesAnMqtt5ClientThatNamesNoId_AnId()
    {
        // mosquitto_sub -V mqttv5 without -i connects so; MQTTnet's server refused it ("Client Identifier not valid").
        int port = TestBroker.FreePort();
        using var stop = new CancellationTokenSource();
        var output = new StringWriter();
        var error = new StringWriter();
        Task<int> run = Task.Run(() => MissionCli.Run(["fleet", "--broker-port", port.ToString(System.Globalization.CultureInfo.InvariantCulture), "--vehicles", "1", "--virtual-time"], output, error, cancellation: stop.Token));
        try
        {
            MqttClientOptions options = new MqttClientOptionsBuilder().WithTcpServer("127.0.0.1", port).WithClientId("").WithProtocolVersion(MQTTnet.Formatter.MqttProtocolVersion.V500).Build();
            Observer? watcher = null;
            for (int i = 0; watcher is null; i++)
            {
                try
                {
                    watcher = await Observer.ConnectAsync(options, "uagv/v2/Clumsy/#");
                }
                catch (Exception) when (i < 100 && !run.IsCompleted && !output.ToString().Contains("vehicles on the broker", StringComparison.Ordinal))
                {
                    await Task.Delay(100); // not listening yet; once it is, a refusal fails the test
                }
            }

            await using (watcher)
            {
                await watcher.WaitFor(s => s.Topic == "uagv/v2/Clumsy/sim1/connection" && (string?)JsonNode.Parse(s.Payload)!["connectionState"] == "ONLINE");
            }

            await stop.CancelAsync();
            Assert.Equal(0, await run.WaitAsync(TimeSpan.FromSeconds(30)));
        }
        finally
        {
            await stop.CancelAsync();
            log.WriteLine($"stdout:\n{output}\nstderr:\n{error}");
        }
    }

    [Fact]
    public void Fleet_RefusesABrokerThatIsNotAnMqttUri_WithoutPrintingIt()
    {
        var output = new StringWriter();
        var error = new StringWriter();
        Assert.Equal(MissionCli.UsageError, MissionCli.Run(["fleet", "--broker", "http://user:secret@host:1883"], output, error));
        Assert.Contains("--broker must be", error.ToString(), StringComparison.Ordinal);
        Assert.DoesNotContain("secret", error.ToString() + output.ToString(), StringComparison.Ordinal);
    }
}
