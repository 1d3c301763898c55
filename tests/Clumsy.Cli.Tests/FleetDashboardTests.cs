using System.Text.Json;
using System.Text.RegularExpressions;
using Clumsy.Dashboard;
using Clumsy.Sim;
using Clumsy.Sim.Cli;
using Clumsy.Sim.Fleet;
using ClumsyCore;

namespace Clumsy.Vda5050.Tests;

/// <summary><c>fleet --dashboard</c>: the fleet's vehicles on the page, whose buttons are the instant actions a master would send.</summary>
public sealed partial class FleetDashboardTests
{
    private static readonly TimeSpan s_patience = TimeSpan.FromSeconds(60);

    [Fact]
    public async Task The_buttons_are_startPause_stopPause_cancelOrder_and_DriveStop_and_the_page_shows_the_order()
    {
        // Real time: the vehicle's worker drives the edges on its own threads.
        using var sim = new SimulatedVehicle("v1", DriveClock.RealTime, new SimulatedVehicleOptions { Seed = 1 });
        sim.Timeout = TimeSpan.FromSeconds(5); // a loaded machine must not trip the watchdog here
        using var vehicle = new Vda5050Vehicle(sim, new Vda5050VehicleOptions { SerialNumber = "v1", Capabilities = new VehicleCapabilities { MapId = Orders.Map } });
        using var view = new FleetDashboardVehicle(sim, vehicle);
        Assert.Equal("v1", view.Id);

        Order order = Orders.Line("o1", 0, 2, 0, (0, 0), (20, 0), (40, 0));
        Assert.Equal(OrderOutcome.Accepted, vehicle.ReceiveOrder(order).Outcome);
        Assert.True(await Eventually(() => sim.ActualSpeed > 50), "the vehicle drives the order");

        VehicleFrame frame = view.Capture();
        Assert.Equal("running", frame.State);
        Assert.Contains("order o1", frame.Activity, StringComparison.Ordinal);
        Assert.Contains(frame.Rows, r => r.Name == "node n2" && r.State == "Horizon");
        VehicleScene scene = view.CaptureScene();
        Assert.Contains(scene.Paths, p => !p.Dashed && p.Points[^1] == (20_000, 0));
        Assert.Contains(scene.Paths, p => p.Dashed && p.Points[^1] == (40_000, 0));

        DashboardCommandResult pause = view.Execute(DashboardCommand.Pause);
        Assert.True(pause.Accepted, pause.Message);
        Assert.StartsWith("startPause", pause.Message, StringComparison.Ordinal);
        Assert.True(await Eventually(() => view.Capture().State == "paused" && sim.ActualSpeed == 0), "startPause brings the vehicle to rest, paused");

        DashboardCommandResult resume = view.Execute(DashboardCommand.Resume);
        Assert.True(resume.Accepted, resume.Message);
        Assert.Contains("stopPause", resume.Message, StringComparison.Ordinal);
        Assert.True(await Eventually(() => sim.ActualSpeed > 50), "stopPause drives on");

        DashboardCommandResult cancel = view.Execute(DashboardCommand.Cancel);
        Assert.True(cancel.Accepted, cancel.Message);
        Assert.Contains("cancelOrder", cancel.Message, StringComparison.Ordinal);
        Assert.True(await Eventually(() => sim.ActualSpeed == 0), "cancelOrder stops the vehicle");
        Assert.False(view.Execute(DashboardCommand.Cancel).Accepted); // nothing left to cancel: FAILED, as a master would see it

        Assert.Equal(OrderOutcome.Accepted, vehicle.ReceiveOrder(Orders.Line("o2", 0, (sim.TruePose.X / 1000, 0), (30, 0))).Outcome);
        Assert.True(await Eventually(() => sim.ActualSpeed > 50), "the next order drives");
        Assert.NotEmpty(view.DriveTasks); // the edge's DriveTask, seen as the dashboard's updates see it
        DashboardCommandResult stop = view.Execute(DashboardCommand.EmergencyStop);
        Assert.True(stop.Accepted, stop.Message);
        Assert.Equal(0, sim.Snapshot().CommandedSpeed);
        Assert.True(await Eventually(() => view.Capture().State == "halted"), "DriveStop is a safety stop of the order");
    }

    [Fact]
    public async Task Fleet_with_a_dashboard_url_serves_every_vehicle()
    {
        int port = TestBroker.FreePort();
        using var stop = new CancellationTokenSource();
        var inner = new StringWriter();
        TextWriter output = TextWriter.Synchronized(inner);
        Task<int> run = Task.Factory.StartNew(
            () => MissionCli.Run(["fleet", "--broker-port", port.ToString(System.Globalization.CultureInfo.InvariantCulture), "--vehicles", "2", "--watchdog-ms", "5000", "--dashboard-url", "http://127.0.0.1:0/"], output, TextWriter.Null, cancellation: stop.Token),
            TaskCreationOptions.LongRunning);
        try
        {
            Match? address = null;
            Assert.True(await Eventually(() => (address = AddressPattern().Match(Text(output, inner))).Success || run.IsCompleted), Text(output, inner));
            using var client = new HttpClient { BaseAddress = new Uri(address!.Value), Timeout = s_patience };
            string[] ids = [];
            Assert.True(await Eventually(() =>
            {
                using JsonDocument doc = JsonDocument.Parse(client.GetStringAsync("api/state").GetAwaiter().GetResult());
                ids = [.. doc.RootElement.GetProperty("vehicles").EnumerateArray().Select(v => v.GetProperty("id").GetString()!)];
                return ids.Length == 2;
            }));
            Assert.Equal(["sim1", "sim2"], ids);
        }
        finally
        {
            await stop.CancelAsync();
            await Task.WhenAny(run, Task.Delay(s_patience));
        }

        Assert.True(run.IsCompleted);
        Assert.Equal(0, await run);
    }

    private static string Text(TextWriter synchronized, StringWriter inner)
    {
        lock (synchronized)
        {
            return inner.ToString();
        }
    }

    private static async Task<bool> Eventually(Func<bool> condition)
    {
        DateTime end = DateTime.UtcNow + s_patience;
        while (DateTime.UtcNow < end && !condition())
        {
            await Task.Delay(50);
        }

        return condition();
    }

    [GeneratedRegex(@"http://127\.0\.0\.1:\d+/")]
    private static partial Regex AddressPattern();
}
