using System.Text.Json;
using Clumsy.Sim.Missions;
using ClumsyCore;

namespace Clumsy.Dashboard.Tests;

/// <summary>A mission run on the dashboard: its buttons act through the queue and DriveStop, as a program's would.</summary>
public sealed class MissionTests
{
    /// <summary>Runs a mission (virtual time, paced) on a thread of its own; the runner takes part in its clock there.</summary>
    internal static (Task<MissionResult> Run, MissionDashboard Observer, string Out) StartMission(DashboardServer server, string mission, double pace = 1.0)
    {
        var observer = new MissionDashboard(server, pace);
        string outDir = Path.Combine(Path.GetTempPath(), "clumsy-dashboard-tests", Guid.NewGuid().ToString("N"));
        var options = new MissionRunOptions
        {
            MissionPath = Support.MissionPath(mission),
            VirtualTime = true,
            OutputDirectory = outDir,
            Progress = ProgressMode.None,
            Observer = observer,
        };
        Task<MissionResult> run = Task.Factory.StartNew(() => MissionRunner.Run(options, TextWriter.Null), TaskCreationOptions.LongRunning);
        return (run, observer, outDir);
    }

    [Fact]
    public async Task Pause_resume_and_cancel_act_on_the_missions_queue()
    {
        await using DashboardServer server = await Support.StartAsync();
        (Task<MissionResult> run, MissionDashboard observer, string outDir) = StartMission(server, "long-wait.json");
        try
        {
            MissionRunView view = await observer.RunStarted.WaitAsync(Support.Patience);
            using HttpClient client = Support.Client(server);

            (int status, JsonElement body) = await Support.PostAsync(client, "agv", "pause");
            Assert.Equal(200, status);
            Assert.Contains("holds before its next row", body.GetProperty("message").GetString(), StringComparison.Ordinal);
            Assert.True(view.Queue.IsPaused);
            Assert.True(await Support.EventuallyAsync(() => State(server) == "pausing"), "the page says the queue is pausing (the running row goes on)");

            Assert.Equal(200, (await Support.PostAsync(client, "agv", "resume")).Status);
            Assert.False(view.Queue.IsPaused);

            (status, body) = await Support.PostAsync(client, "agv", "cancel");
            Assert.Equal(200, status);
            Assert.Contains("1 waiting row(s) skipped", body.GetProperty("message").GetString(), StringComparison.Ordinal);
            MissionResult result = await run.WaitAsync(Support.Patience);
            Assert.Equal(1, result.ExitCode);
            Assert.Equal([QueueItemState.Failed, QueueItemState.Skipped], result.Rows.Select(r => r.State));

            await observer.RunEnded.WaitAsync(Support.Patience);
            (status, body) = await Support.PostAsync(client, "agv", "pause");
            Assert.Equal(409, status);
            Assert.Equal("the run is over", body.GetProperty("message").GetString());
            server.UpdateNow();
            JsonElement v = (await Support.GetJsonAsync(client, "api/state")).GetProperty("vehicles")[0];
            Assert.Equal("ended", v.GetProperty("state").GetString());
            Assert.Equal("Skipped", v.GetProperty("rows")[1].GetProperty("state").GetString());
            Assert.Contains(v.GetProperty("stops").EnumerateArray(), s => s.GetProperty("why").GetString() == "stopped (cancel)");
        }
        finally
        {
            await StopAsync(run, observer, outDir);
        }
    }

    [Fact]
    public async Task Emergency_stop_zeroes_the_drives_through_DriveStop_and_the_page_shows_where_and_why()
    {
        await using DashboardServer server = await Support.StartAsync();
        (Task<MissionResult> run, MissionDashboard observer, string outDir) = StartMission(server, "short-legs.json");
        try
        {
            MissionRunView view = await observer.RunStarted.WaitAsync(Support.Patience);
            using HttpClient client = Support.Client(server);
            Assert.True(await Support.EventuallyAsync(() => view.Vehicle.ActualSpeed > 100), "the vehicle drives");

            (int status, JsonElement body) = await Support.PostAsync(client, "agv", "estop");
            Assert.Equal(200, status);
            Assert.Contains("DriveStop", body.GetProperty("message").GetString(), StringComparison.Ordinal);
            Assert.Equal(0, view.Vehicle.Snapshot().CommandedSpeed);

            MissionResult result = await run.WaitAsync(Support.Patience);
            Assert.Equal(1, result.ExitCode);
            Assert.Equal(QueueItemState.Failed, result.Rows[0].State);
            server.UpdateNow();
            JsonElement v = (await Support.GetJsonAsync(client, "api/state")).GetProperty("vehicles")[0];
            Assert.Equal(0, v.GetProperty("commandedSpeed").GetDouble());
            Assert.Contains(v.GetProperty("stops").EnumerateArray(), s => s.GetProperty("why").GetString() == "DriveStop");
            Assert.True(v.GetProperty("ticks").GetProperty("count").GetInt64() > 10, "the ticks of the run are counted");
        }
        finally
        {
            await StopAsync(run, observer, outDir);
        }
    }

    [Fact]
    public async Task The_scene_has_the_missions_planned_lines_and_obstacles()
    {
        await using DashboardServer server = await Support.StartAsync();
        (Task<MissionResult> run, MissionDashboard observer, string outDir) = StartMission(server, "short-legs.json", pace: 50);
        try
        {
            await observer.RunStarted.WaitAsync(Support.Patience);
            server.UpdateNow();
            using HttpClient client = Support.Client(server);
            JsonElement scene = (await Support.GetJsonAsync(client, "api/scene")).GetProperty("vehicles")[0];
            JsonElement[] paths = [.. scene.GetProperty("paths").EnumerateArray()];
            Assert.Equal(16, paths.Length);
            Assert.Equal("row 3.0", paths[3].GetProperty("label").GetString());
            Assert.Equal([4500.0, 0, 6000, 0], paths[3].GetProperty("points").EnumerateArray().Select(p => p.GetDouble()));
            JsonElement[] obstacles = [.. scene.GetProperty("obstacles").EnumerateArray()];
            Assert.Equal(["rack", "pallet"], obstacles.Select(o => o.GetProperty("name").GetString()));
            Assert.Equal("3 s – 30 s", obstacles[1].GetProperty("times").GetString());
            Assert.Equal(1000, scene.GetProperty("wheelbase").GetDouble());
        }
        finally
        {
            await StopAsync(run, observer, outDir);
        }
    }

    private static string? State(DashboardServer server)
    {
        server.UpdateNow();
        using JsonDocument doc = JsonDocument.Parse(StateJson(server));
        return doc.RootElement.GetProperty("vehicles").EnumerateArray().FirstOrDefault().TryGetProperty("state", out JsonElement s) ? s.GetString() : null;
    }

    private static string StateJson(DashboardServer server)
    {
        using HttpClient client = Support.Client(server);
        return client.GetStringAsync("api/state").GetAwaiter().GetResult();
    }

    /// <summary>Ends a run the test left going (cancel through the queue), bounded, and removes its output.</summary>
    internal static async Task StopAsync(Task<MissionResult> run, MissionDashboard observer, string outDir)
    {
        if (!run.IsCompleted && observer.RunStarted.IsCompletedSuccessfully)
        {
            MissionRunView view = await observer.RunStarted;
            view.Queue.Stop("the test is over");
        }

        await Task.WhenAny(run, Task.Delay(Support.Patience));
        Assert.True(run.IsCompleted, "the mission run ended");
        try
        {
            Directory.Delete(outDir, recursive: true);
        }
        catch (IOException)
        {
        }
    }
}
