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
            Assert.Contains("the vehicle stops now and is held", body.GetProperty("message").GetString(), StringComparison.Ordinal);
            Assert.True(view.MotionPaused);
            Assert.True(await Support.EventuallyAsync(() => State(server) == "paused"), "the page says the vehicle is paused");

            Assert.Equal(200, (await Support.PostAsync(client, "agv", "resume")).Status);
            Assert.False(view.MotionPaused);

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
    public async Task Pause_stops_the_vehicle_in_the_middle_of_a_row_and_resume_drives_it_on_to_the_end()
    {
        await using DashboardServer server = await Support.StartAsync();
        (Task<MissionResult> run, MissionDashboard observer, string outDir) = StartMission(server, "long-line.json");
        try
        {
            MissionRunView view = await observer.RunStarted.WaitAsync(Support.Patience);
            using HttpClient client = Support.Client(server);
            Assert.True(await Support.EventuallyAsync(() => view.Vehicle.ActualSpeed > 500 && view.Vehicle.TruePose.X > 2000), "the vehicle drives");

            Assert.Equal(200, (await Support.PostAsync(client, "agv", "pause")).Status);
            Assert.True(await Support.EventuallyAsync(() => view.Vehicle.ActualSpeed == 0), "the vehicle stops in the row");
            double x = view.Vehicle.TruePose.X;
            Assert.InRange(x, 2000, 20_000); // in the middle of the 24 m line
            long at = view.Vehicle.Clock.Timestamp;
            Assert.True(await Support.EventuallyAsync(() => view.Vehicle.Clock.Timestamp - at > 2_000_000_000), "vehicle time goes on while paused");
            Assert.Equal(0, view.Vehicle.ActualSpeed);
            Assert.InRange(view.Vehicle.TruePose.X, x - 1, x + 1); // held
            Assert.Equal(QueueItemState.Running, view.Queue.queueInfo[0].State); // the row is not failed by the pause
            Assert.Contains("paused", view.CurrentActivity, StringComparison.Ordinal);
            Assert.Contains(view.DriveTasks, t => view.StoppedByPause(t)); // the movement the pause stopped
            server.UpdateNow();
            JsonElement stops = (await Support.GetJsonAsync(client, "api/state")).GetProperty("vehicles")[0].GetProperty("stops");
            Assert.Contains(stops.EnumerateArray(), s => s.GetProperty("why").GetString() == "paused");
            Assert.DoesNotContain(stops.EnumerateArray(), s => s.GetProperty("why").GetString() == "stopped (cancel)");

            Assert.Equal(200, (await Support.PostAsync(client, "agv", "resume")).Status);
            MissionResult result = await run.WaitAsync(Support.Patience);
            Assert.Equal(0, result.ExitCode);
            Assert.Equal([QueueItemState.Done], result.Rows.Select(r => r.State));
            Assert.InRange(view.Vehicle.TruePose.X, 23_900, 24_100); // driven on to the end of the line
        }
        finally
        {
            await StopAsync(run, observer, outDir);
        }
    }

    [Fact]
    public async Task Cancel_while_paused_fails_the_row_and_nothing_drives_again()
    {
        await using DashboardServer server = await Support.StartAsync();
        (Task<MissionResult> run, MissionDashboard observer, string outDir) = StartMission(server, "long-line.json");
        try
        {
            MissionRunView view = await observer.RunStarted.WaitAsync(Support.Patience);
            using HttpClient client = Support.Client(server);
            await PauseWhileDrivingAsync(view, client);
            double x = view.Vehicle.TruePose.X;

            Assert.Equal(200, (await Support.PostAsync(client, "agv", "cancel")).Status);
            MissionResult result = await run.WaitAsync(Support.Patience);
            Assert.Equal(1, result.ExitCode);
            Assert.Equal([QueueItemState.Failed], result.Rows.Select(r => r.State));
            Assert.False(view.MotionPaused);
            Assert.InRange(view.Vehicle.TruePose.X, x - 1, x + 1); // it did not drive on
            Assert.Equal(0, view.Vehicle.DObject.Read().Speed);
        }
        finally
        {
            await StopAsync(run, observer, outDir);
        }
    }

    [Fact]
    public async Task Emergency_stop_while_paused_ends_the_hold_as_a_safety_stop_and_nothing_drives_again()
    {
        await using DashboardServer server = await Support.StartAsync();
        (Task<MissionResult> run, MissionDashboard observer, string outDir) = StartMission(server, "long-line.json");
        try
        {
            MissionRunView view = await observer.RunStarted.WaitAsync(Support.Patience);
            using HttpClient client = Support.Client(server);
            await PauseWhileDrivingAsync(view, client);
            Assert.True(await Support.EventuallyAsync(() => view.CurrentActivity?.Contains("paused", StringComparison.Ordinal) == true), "the hold runs");
            double x = view.Vehicle.TruePose.X;

            Assert.Equal(200, (await Support.PostAsync(client, "agv", "estop")).Status);
            Assert.True(await Support.EventuallyAsync(() => view.Queue.State == QueueState.Halted), "the queue halts after the safety stop");
            Assert.Equal(QueueItemState.Failed, view.Queue.queueInfo[0].State);
            Assert.Equal(0, view.Vehicle.DObject.Read().Speed);
            view.ResumeMotion(); // a resume of the motion alone starts nothing: the row has ended
            await Task.Delay(500); // (a halted run's virtual clock need not move on: nothing waits on it)
            Assert.InRange(view.Vehicle.TruePose.X, x - 1, x + 1);
            Assert.Equal(0, view.Vehicle.DObject.Read().Speed);
            Assert.All(view.DriveTasks, t => Assert.True(t.IsCompleted));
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

    /// <summary>Waits until the vehicle drives, pauses it through the dashboard, and waits until it stands.</summary>
    private static async Task PauseWhileDrivingAsync(MissionRunView view, HttpClient client)
    {
        Assert.True(await Support.EventuallyAsync(() => view.Vehicle.ActualSpeed > 500), "the vehicle drives");
        Assert.Equal(200, (await Support.PostAsync(client, "agv", "pause")).Status);
        Assert.True(await Support.EventuallyAsync(() => view.Vehicle.ActualSpeed == 0), "the vehicle stops");
    }
}
